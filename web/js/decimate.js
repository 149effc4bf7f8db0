// Keeps a time plot's cost bounded however long the run: past a budget of points, the frames
// are cut into buckets of consecutive steps and each bucket keeps its first and last sample and,
// for every series, the samples at its minimum and maximum (so no peak or saturation is lost);
// or, for smooth series ('stride'), only its first sample, a bucket per pixel or so.
// Buckets are a power of two long and only the last one is recomputed as frames arrive, so an
// update costs the new frames, except when the bucket length doubles.

export class Decimator {
  // columns: the store columns plotted against t; budget: the most points handed to the plot;
  // mode: 'extremes' (default) or 'stride'.
  constructor(columns, budget = 2000, mode = 'extremes') {
    this.columns = columns;
    this.mode = mode;
    this.setBudget(budget);
    this.reset();
  }

  setBudget(budget) {
    if (budget === this.budget) return;
    this.budget = budget;
    const perBucket = this.mode === 'stride' ? 1 : 2 + 2 * this.columns.length;
    this.buckets = Math.max(16, Math.floor(budget / perBucket));
    this.size = -1;  // rebuild on the next call
  }

  reset() {
    this.size = 0;        // steps per bucket
    this.version = -1;
    this.done = 0;        // steps in complete buckets
    this.committed = 0;   // output points of the complete buckets
    this.length = 0;      // output points, the partial bucket included
    this.out = null;
  }

  // The arrays for uPlot: [t, ...columns], views of the store when the run fits the budget.
  data(store) {
    const n = store.length;
    if (n <= this.budget) {
      this.reset();
      return [store.col('t', n), ...this.columns.map((c) => store.col(c, n))];
    }
    let size = 1;
    while (n / size > this.buckets) size *= 2;
    if (size !== this.size || store.version !== this.version || n < this.done) {
      this.reset();
      this.size = size;
      this.version = store.version;
      this.allocate(Math.ceil(n / size) * (2 + 2 * this.columns.length) + 64);
    }
    this.length = this.committed;
    for (let i0 = this.done; i0 < n; i0 += size) {
      const i1 = Math.min(n, i0 + size);
      this.emit(store, i0, i1);
      if (i1 - i0 === size) {
        this.done = i1;
        this.committed = this.length;
      }
    }
    if (this.mode === 'stride' && this.done < n) this.emitIndex(store, n - 1);  // the latest sample
    return [this.out[0].subarray(0, this.length), ...this.out.slice(1).map((a) => a.subarray(0, this.length))];
  }

  allocate(capacity) {
    this.out = Array.from({ length: this.columns.length + 1 }, () => new Float64Array(capacity));
  }

  emit(store, i0, i1) {
    if (this.mode === 'stride') {
      if (i1 - i0 === this.size) this.emitIndex(store, i0);
      return;
    }
    const picks = [i0, i1 - 1];
    for (const name of this.columns) {
      const v = store.cols[name];
      let lo = i0;
      let hi = i0;
      for (let i = i0 + 1; i < i1; i++) {
        if (v[i] < v[lo]) lo = i;
        if (v[i] > v[hi]) hi = i;
      }
      picks.push(lo, hi);
    }
    picks.sort((a, b) => a - b);
    let last = -1;
    for (const i of picks) {
      if (i === last) continue;
      last = i;
      this.emitIndex(store, i);
    }
  }

  emitIndex(store, i) {
    if (this.length === this.out[0].length) {
      this.out = this.out.map((a) => {
        const b = new Float64Array(a.length * 2);
        b.set(a);
        return b;
      });
    }
    const k = this.length++;
    this.out[0][k] = store.cols.t[i];
    for (let c = 0; c < this.columns.length; c++) this.out[c + 1][k] = store.cols[this.columns[c]][i];
  }
}
