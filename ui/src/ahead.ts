// Imported first by main.ts, so that it runs before every other module of the page: sends the
// session's first requests (lib/ahead.ts) and waits only for the session's answer (a few ms; at
// most kWaitMs, so that a slow server never holds the page back), so that the state's record and
// first cloud are on their way while three.js loads and the app mounts. Top-level await: later
// modules evaluate after it.
import { AheadFetch, sendFirstRequests } from './lib/ahead';

export const ahead = new AheadFetch((input, init) => fetch(input, init));
const kWaitMs = 1000;
await Promise.race([sendFirstRequests(ahead), new Promise((ok) => setTimeout(ok, kWaitMs))]);
