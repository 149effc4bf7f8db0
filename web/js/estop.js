// The software stop (POST /api/v1/estop): "Stop all" engages it, a latched banner shows it in
// every view until Release. Its state follows the fleet stream's `estop` messages; releasing it
// starts nothing. It is not an emergency stop: a hardware stop must not depend on this page.

export class SoftwareStop {
  // els: {banner, pill, engage, release, message}; onChange(engaged) after each change.
  constructor(api, els, { onChange, onError } = {}) {
    this.api = api;
    this.els = els;
    this.onChange = onChange;
    this.onError = onError;
    this.engaged = null;  // unknown until the stream or a reply says
    els.engage.addEventListener('click', () => this.request(true));
    els.release.addEventListener('click', () => this.request(false));
  }

  set(engaged) {
    engaged = !!engaged;
    if (engaged === this.engaged) return;
    const focusWasOnRelease = document.activeElement === this.els.release;
    this.engaged = engaged;
    this.els.banner.hidden = !engaged;
    this.els.pill.hidden = !engaged;
    this.els.engage.setAttribute('aria-pressed', String(engaged));
    // Focus on a button about to be hidden goes to the one that takes its place.
    if (!engaged && focusWasOnRelease) this.els.engage.focus();
    this.onChange?.(engaged);
  }

  async request(engaged) {
    const button = engaged ? this.els.engage : this.els.release;
    button.disabled = true;
    try {
      const body = await this.api.setEstop(engaged);
      this.set(body.engaged);
      if (engaged) {
        const stopped = body.stopped;
        this.els.message.textContent = `Stopped ${stopped} session${stopped === 1 ? '' : 's'}; every robot got 0 0.`;
      } else {
        this.els.message.textContent = '';
      }
    } catch (error) {
      this.onError?.(error);
    } finally {
      button.disabled = false;
    }
  }
}
