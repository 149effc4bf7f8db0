// Of requests made one after the other whose answers come back in any order, the last one
// wins: claim() at the request returns a check to make when its answer is back, true while
// no later claim (or drop()) came.
export class LatestClaim {
  constructor() { this.count = 0; }

  claim() {
    const n = ++this.count;
    return () => n === this.count;
  }

  // Every request under way gives way (to nothing: a Clear, say).
  drop() { this.count += 1; }
}
