// The help overlay (`?` or the ? button): every key and mouse action, from the tables in keys.ts.

import { keyBindings, mouseBindings } from './keys';

export class HelpOverlay {
  private el: HTMLElement;

  constructor(host: HTMLElement) {
    this.el = document.createElement('div');
    this.el.id = 'help';
    this.el.hidden = true;
    this.el.setAttribute('role', 'dialog');
    this.el.setAttribute('aria-label', 'keys and mouse');
    const box = document.createElement('div');
    box.className = 'help-box';
    const h = document.createElement('h2');
    h.textContent = 'Keys and mouse';
    box.appendChild(h);
    box.appendChild(this.table('keys', keyBindings.map((b) => [b.label, b.help])));
    box.appendChild(this.table('mouse (in the 3D view)', mouseBindings.map((b) => [b.label, b.help])));
    const replay = document.createElement('p');
    replay.id = 'help-replay';
    replay.textContent =
      'Replay: the timeline under the view holds what this page received of the session, frame by frame, for the last 60 s ' +
      '(from when it joined; a reset starts it anew), or an MCAP recording from its open menu (a file on disk or the server\'s, ' +
      'serve --data-dir: the robot\'s links and the orientations are not in a recording, the plots are complete). ' +
      'Marks: touch green, push yellow, fault red. The view and every plot follow the cursor; the session runs on meanwhile.';
    box.appendChild(replay);
    const foot = document.createElement('p');
    foot.textContent = 'Press ? or click anywhere to close. The header buttons do the same as the keys; the panel on the left sets parameters and disturbance sizes.';
    box.appendChild(foot);
    this.el.appendChild(box);
    this.el.onclick = () => this.close();
    host.appendChild(this.el);
  }

  private table(caption: string, rows: string[][]): HTMLTableElement {
    const t = document.createElement('table');
    const c = t.createCaption();
    c.textContent = caption;
    for (const [k, v] of rows) {
      const tr = t.insertRow();
      const th = document.createElement('th');
      const kbd = document.createElement('kbd');
      kbd.textContent = k;
      th.appendChild(kbd);
      tr.appendChild(th);
      tr.insertCell().textContent = v;
    }
    return t;
  }

  get isOpen(): boolean {
    return !this.el.hidden;
  }
  toggle(): void {
    this.el.hidden = !this.el.hidden;
  }
  close(): void {
    this.el.hidden = true;
  }
}
