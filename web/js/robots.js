// The robots view: the robots the server's bridge knows.

import { ApiError } from './api.js';

export async function showRobots(api, box) {
  try {
    const body = await api.get('/api/v1/robots');
    const list = Array.isArray(body) ? body : body.robots || [];
    if (!list.length) {
      box.textContent = 'No robot has connected to this server.';
      return;
    }
    const table = document.createElement('table');
    table.className = 'sessions-table';
    table.innerHTML = '<caption class="sr-only">Robots</caption><thead><tr><th scope="col">id</th>'
      + '<th scope="col">link</th><th scope="col">transport</th><th scope="col">session</th></tr></thead><tbody></tbody>';
    const tbody = table.querySelector('tbody');
    for (const r of list) {
      const tr = document.createElement('tr');
      for (const text of [r.id, r.connected ? 'connected' : 'disconnected', r.transport ?? '', r.session ?? '–']) {
        const td = document.createElement('td');
        td.textContent = String(text);
        tr.append(td);
      }
      tbody.append(tr);
    }
    box.replaceChildren(table);
  } catch (error) {
    box.textContent = error instanceof ApiError && error.status === 404
      ? 'This server has no robot bridge.'
      : `Robots unavailable: ${error.message}`;
  }
}

