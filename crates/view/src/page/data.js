"use strict";
// The page's data: typed arrays arrive as base64 of their little-endian bytes.
const Pivot = {};

Pivot.decode = function (a) {
  if (!a) return null;
  const bin = atob(a.b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  const Type = { f32: Float32Array, f64: Float64Array, u32: Uint32Array, u8: Uint8Array }[a.type];
  return new Type(bytes.buffer);
};

// The last index whose time is at or before t (0 when t is before the first).
Pivot.indexAt = function (times, count, t) {
  let lo = 0, hi = count - 1;
  if (count === 0) return -1;
  if (t >= times[hi]) return hi;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (times[mid] <= t + 1e-9) lo = mid; else hi = mid - 1;
  }
  return lo;
};

Pivot.STATUS = ["met", "scaled", "conflict", "infeasible"];
Pivot.FLAGS = [[1, "e-stop"], [2, "held"], [4, "RCM lost"], [8, "insertion limited"], [16, "watchdog"], [32, "limit crossed"]];

// A number with a fixed count of significant digits, as the readout shows it.
Pivot.fmt = function (v, digits) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (v === 0) return "0";
  return Number(v.toPrecision(digits || 4)).toString();
};
