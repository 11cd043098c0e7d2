<script lang="ts">
  // One numeric parameter: label, value with its unit, and a tooltip that says what it is and in
  // which unit ("no unit" for counts and ratios). A slider when both bounds are given, with a number box beside it.
  interface Props {
    label: string;
    unit: string;
    tip: string;
    value: number | null;
    min?: number;
    max?: number;
    step?: number;
    testid: string;
    slider?: boolean;
    disabled?: boolean;
    oninput?: (v: number) => void;
  }
  let { label, unit, tip, value = $bindable(), min, max, step = 1, testid, slider = true, disabled = false, oninput }: Props = $props();
  // Show the value at the step's precision (a slider's float noise stays out of the box).
  const decimals = $derived(Math.min(6, Math.max(0, -Math.floor(Math.log10(step > 0 ? step : 1)))));
  const shown = $derived(value === null || value === undefined ? '' : Number(value.toFixed(decimals)));
  const title = $derived(`${tip}${unit ? ` (unit: ${unit})` : ' (no unit)'}${min !== undefined && max !== undefined ? `, ${min}–${max}` : ''}`);

  function set(e: Event) {
    const raw = (e.target as HTMLInputElement).value;
    // An emptied box clears an optional parameter (null), rather than setting 0.
    if (raw.trim() === '') {
      value = null;
      return;
    }
    const v = Number(raw);
    if (!Number.isFinite(v)) return;
    value = v;
    oninput?.(v);
  }
</script>

<label class="param" {title}>
  <span class="param-label">{label}{#if unit}<span class="unit"> ({unit})</span>{/if}</span>
  <span class="param-inputs">
    {#if slider && min !== undefined && max !== undefined}
      <input type="range" {min} {max} {step} value={value ?? min} {disabled} oninput={set} data-testid={`${testid}-slider`} />
    {/if}
    <input type="number" {min} {max} {step} value={shown} {disabled} onchange={set} data-testid={testid} />
  </span>
</label>
