<script lang="ts">
  // One job's progress: its stage, a bar of its fraction, and a cancel button while it runs.
  import type { JobStatus } from '../lib/api';
  interface Props { job: JobStatus; oncancel?: (id: string) => void }
  let { job, oncancel }: Props = $props();
  const pct = $derived(Math.round(100 * Math.min(1, Math.max(0, job.fraction ?? 0))));
</script>

<div class="job {job.state}" data-testid={`job-${job.id}`} data-state={job.state} title={job.note ?? ''}>
  <div class="job-line">
    <span class="job-kind">{job.kind || job.id}</span>
    <span class="job-stage">{job.stage || (job.state === 'running' ? 'starting' : job.state)}</span>
    <span class="job-pct">{job.state === 'running' ? `${pct} %` : job.state}</span>
    {#if job.state === 'running' && oncancel}
      <button class="small" data-testid={`job-cancel-${job.id}`} title="Stop this job (a GA run pauses and can resume)" onclick={() => oncancel(job.id)}>✕</button>
    {/if}
  </div>
  <div class="bar"><div class="fill" style:width={`${job.state === 'running' ? pct : 100}%`}></div></div>
</div>
