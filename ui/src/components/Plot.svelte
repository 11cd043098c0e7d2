<script lang="ts">
  // A live uPlot chart: x plus one or more series, redrawn when `data` changes.
  import uPlot from 'uplot';
  import 'uplot/dist/uPlot.min.css';
  import { onDestroy } from 'svelte';

  interface Props {
    title: string;
    xLabel: string;
    series: { label: string; colour: string; scale?: string }[];
    data: number[][];
    testid: string;
    height?: number;
  }
  let { title, xLabel, series, data, testid, height = 150 }: Props = $props();
  let host: HTMLDivElement;
  let plot: uPlot | null = null;

  function make() {
    plot?.destroy();
    const scales: Record<string, uPlot.Scale> = { x: { time: false } };
    const axes: uPlot.Axis[] = [{ label: xLabel, stroke: '#aab', grid: { stroke: '#2a3038' } }];
    const seen = new Set<string>();
    for (const s of series) {
      const scale = s.scale ?? 'y';
      if (seen.has(scale)) continue;
      seen.add(scale);
      scales[scale] = {};
      axes.push({ scale, stroke: s.colour, grid: { stroke: '#2a3038' }, side: seen.size === 1 ? 3 : 1, size: 48 });
    }
    plot = new uPlot(
      {
        title, width: Math.max(200, host.clientWidth), height, scales, axes,
        legend: { live: false },
        series: [{ label: xLabel }, ...series.map((s) => ({ label: s.label, stroke: s.colour, width: 1.5, scale: s.scale ?? 'y' }))],
      },
      data as uPlot.AlignedData,
      host,
    );
  }

  $effect(() => {
    const d = data;
    if (!host) return;
    if (!plot) make();
    else plot.setData(d as uPlot.AlignedData);
  });

  $effect(() => {
    const ro = new ResizeObserver(() => plot?.setSize({ width: Math.max(200, host.clientWidth), height }));
    ro.observe(host);
    return () => ro.disconnect();
  });

  onDestroy(() => plot?.destroy());
</script>

<div class="plot" bind:this={host} data-testid={testid} data-points={data[0]?.length ?? 0}></div>
