// Angle units (the engine works in radians) and number formatting for the page.
export const UNITS = {
  rad: { label: 'rad', factor: 1 },
  mrad: { label: 'mrad', factor: 1e-3 },
  urad: { label: 'µrad', factor: 1e-6 },
  deg: { label: '°', factor: Math.PI / 180 },
  arcsec: { label: '″', factor: Math.PI / 648000 },
};

export const unitNames = Object.keys(UNITS);

export function toUnit(rad, unit) { return rad / UNITS[unit].factor; }
export function label(unit) { return UNITS[unit].label; }

// 4 significant digits, exponent form only outside [1e-3, 1e5).
export function num(v, digits = 4) {
  if (v === null || v === undefined || Number.isNaN(v)) return '—';
  if (!Number.isFinite(v)) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(digits - 1).replace('e', 'e');
  return Number(v.toPrecision(digits)).toString();
}

export function angle(rad, unit, digits = 4) {
  return `${num(toUnit(rad, unit), digits)} ${label(unit)}`;
}
