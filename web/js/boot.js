// Runs before the dashboard's modules (a classic script, so it runs when they cannot): when
// the module graph fails to load, the page says why and what to run, instead of showing a
// form with no plots. The usual cause is a dashboard served without its npm packages (uPlot
// lives in web/node_modules, installed by `npm ci`).
(function boot() {
  const UPLOT = 'node_modules/uplot/dist/uPlot.esm.js';
  let told = false;
  function tell(text) {
    if (told) return;
    told = true;
    const show = () => {
      const el = document.getElementById('boot-error');
      el.textContent = text;
      el.hidden = false;
    };
    if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', show); else show();
  }
  // A module script whose graph did not load fires `error` at its element (it does not
  // bubble: listen in the capture phase).
  document.addEventListener('error', (event) => {
    const el = event.target;
    if (!(el instanceof HTMLScriptElement) || el.type !== 'module') return;
    fetch(UPLOT, { cache: 'no-store' }).then((response) => {
      tell(response.ok
        ? 'The dashboard\'s scripts did not load: reload the page; if that does not help, the browser console names the file.'
        : 'The dashboard cannot start: its npm packages are missing on the server (web/node_modules). '
          + 'Run `npm ci` in the web/ directory (or `bash .ci/install-deps`), then reload this page.');
    }, () => tell('The dashboard\'s scripts did not load: the server cannot be reached.'));
  }, true);
}());
