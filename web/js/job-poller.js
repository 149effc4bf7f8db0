// A background job of the API followed from a panel (the scorecard's compare job, the tuner's):
// polled every `every` ms while it runs, each answer shown. Starting another job or cancelling
// stops the loop under way without a word: each loop holds a ticket, and only the latest
// ticket's answers are shown.
import { ApiError } from './api.js';

export class JobPoller {
  constructor(every) {
    this.every = every;  // [ms] between polls
    this.ticket = 0;
  }

  // A new job: the loop of any earlier one stops. Returns the ticket follow() takes.
  begin() { return ++this.ticket; }
  // Whether `ticket` is still the one followed.
  current(ticket) { return ticket === this.ticket; }

  // Polls `job` with `fetch(job)` while its state is 'running' and hands each answer to
  // `show`; resolves with the last answer, or null once `ticket` is no longer current.
  // Rejects with fetch's error.
  async follow(ticket, job, fetch, show) {
    while (job.state === 'running') {
      await new Promise((r) => setTimeout(r, this.every));
      if (!this.current(ticket)) return null;
      job = await fetch(job);
      if (!this.current(ticket)) return null;
      show(job);
    }
    return job;
  }

  // Stops the loop, then cancels `job` through `request(job)`. A 404 (it had ended, or was
  // cancelled elsewhere) is no error; any other error's text goes to `showError`.
  async cancel(job, request, showError) {
    this.ticket += 1;
    try {
      await request(job);
    } catch (error) {
      if (!(error instanceof ApiError && error.status === 404)) showError(`${error.status ?? ''} ${error.message}`.trim());
    }
  }
}
