// A polygon drawn on the screen pin by pin (the paper's Fig. 6): it closes when the first pin is
// clicked again, then the server selects the voxels inside it along the view direction.

export interface Pin {
  x: number;
  y: number;
  world: [number, number, number];
}

/** Pixels around the first pin that count as clicking it again. */
export const kCloseRadiusPx = 10;

export class PolygonDraft {
  pins: Pin[] = [];
  closed = false;

  /** Adds a pin, or closes the polygon when the click is on the first pin and there are at
   *  least three. Returns what happened ('ignored' once closed, or for a repeat of the last pin). */
  click(pin: Pin): 'added' | 'closed' | 'ignored' {
    if (this.closed) return 'ignored';
    const first = this.pins[0];
    if (first && Math.hypot(pin.x - first.x, pin.y - first.y) <= kCloseRadiusPx) {
      if (this.pins.length < 3) return 'ignored';
      this.closed = true;
      return 'closed';
    }
    const last = this.pins[this.pins.length - 1];
    if (last && Math.hypot(pin.x - last.x, pin.y - last.y) < 2) return 'ignored';
    this.pins.push(pin);
    return 'added';
  }

  undo(): void {
    if (this.closed) this.closed = false;
    else this.pins.pop();
  }

  clear(): void {
    this.pins = [];
    this.closed = false;
  }

  worldPins(): [number, number, number][] {
    return this.pins.map((p) => p.world);
  }
}
