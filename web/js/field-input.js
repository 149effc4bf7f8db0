// The main plot's pointer and keyboard: click to add a waypoint, drag one to move it,
// right-click (or select and Delete) to remove it; drag the background to pan, wheel or +/- to
// zoom, arrows to pan, F to fit.

const round = (v) => Math.round(v * 100) / 100;  // waypoints to the centimetre

export function bindFieldInput(plot) {
  const c = plot.canvas;
  c.addEventListener('pointerdown', (event) => {
    if (event.button !== 0) return;
    const [px, py] = plot.local(event);
    const i = plot.scene.editable ? plot.hit(px, py) : -1;
    c.setPointerCapture(event.pointerId);
    if (i >= 0) {
      plot.selected = i;
      plot.drag = { kind: 'waypoint', index: i, moved: false };
    } else {
      plot.drag = { kind: 'pending', x: px, y: py, cx: plot.view.cx, cy: plot.view.cy };
    }
    plot.dirty = true;
    plot.requestRender();
  });
  c.addEventListener('pointermove', (event) => {
    const [px, py] = plot.local(event);
    plot.onCoords(plot.wx(px), plot.wy(py));
    const d = plot.drag;
    if (!d) return;
    if (d.kind === 'waypoint') {
      plot.scene.waypoints[d.index] = [round(plot.wx(px)), round(plot.wy(py))];
      d.moved = true;
      plot.changed(true);
    } else {
      if (d.kind === 'pending' && Math.hypot(px - d.x, py - d.y) > 4) d.kind = 'pan';
      if (d.kind === 'pan') {
        plot.autoFit = false;
        plot.view.cx = d.cx - (px - d.x) / plot.view.s;
        plot.view.cy = d.cy + (py - d.y) / plot.view.s;
        plot.dirty = true;
        plot.requestRender();
      }
    }
  });
  c.addEventListener('pointerup', (event) => {
    const d = plot.drag;
    plot.drag = null;
    if (!d) return;
    if (d.kind === 'waypoint' && d.moved) plot.changed(false);
    if (d.kind === 'pending' && plot.scene.editable && plot.scene.mode === 'path') {
      const [px, py] = plot.local(event);
      plot.scene.waypoints.push([round(plot.wx(px)), round(plot.wy(py))]);
      plot.selected = plot.scene.waypoints.length - 1;
      plot.changed(false);
    }
  });
  c.addEventListener('pointercancel', () => { plot.drag = null; });
  c.addEventListener('contextmenu', (event) => {
    const [px, py] = plot.local(event);
    const i = plot.scene.editable ? plot.hit(px, py) : -1;
    if (i < 0) return;
    event.preventDefault();
    plot.remove(i);
  });
  c.addEventListener('wheel', (event) => {
    event.preventDefault();
    const [px, py] = plot.local(event);
    plot.zoom(Math.exp(-event.deltaY * 0.0015), px, py);
  }, { passive: false });
  c.addEventListener('keydown', (event) => {
    const k = event.key;
    if ((k === 'Delete' || k === 'Backspace') && plot.selected >= 0 && plot.scene.editable) {
      event.preventDefault();
      plot.remove(plot.selected);
    } else if (k === '+' || k === '=') plot.zoom(1.25, plot.width / 2, plot.height / 2);
    else if (k === '-') plot.zoom(0.8, plot.width / 2, plot.height / 2);
    else if (k === 'f' || k === '0') { plot.fit(); plot.requestRender(); }
    else if (k === 'Escape') { plot.selected = -1; plot.dirty = true; plot.requestRender(); }
    else if (k.startsWith('Arrow')) {
      event.preventDefault();
      const step = 40 / plot.view.s;
      plot.autoFit = false;
      if (k === 'ArrowLeft') plot.view.cx -= step;
      if (k === 'ArrowRight') plot.view.cx += step;
      if (k === 'ArrowUp') plot.view.cy += step;
      if (k === 'ArrowDown') plot.view.cy -= step;
      plot.dirty = true;
      plot.requestRender();
    }
  });
}
