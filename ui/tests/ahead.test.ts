import { describe, expect, it } from 'vitest';
import * as THREE from 'three';
import { AheadFetch, firstCloudPath, kFirstCloudPoints, sendFirstRequests } from '../src/lib/ahead';
import { Api } from '../src/lib/api';

/** A fake server: answers by path, counts the requests it got. */
function server(session: unknown, status = 200) {
  const got: string[] = [];
  const fetchFn = async (input: string, init?: RequestInit) => {
    got.push(`${init?.method ?? 'GET'} ${input}`);
    if (input === '/api/v1/session') return new Response(JSON.stringify(session), { status });
    return new Response(`answer ${got.length} to ${input}`, { status: 200 });
  };
  return { got, fetchFn };
}

describe('requests sent ahead', () => {
  it('asks for the session, then its state record and first cloud, before anyone asks', async () => {
    const s = server({ state: { series: 'E 10.5', index: 2 } });
    const ahead = new AheadFetch(s.fetchFn);
    await sendFirstRequests(ahead);
    const cloud = firstCloudPath({ series: 'E 10.5', index: 2 });
    expect(cloud).toBe(`/api/v1/states/E%2010.5/2/cloud?max_points=${kFirstCloudPoints}`);
    expect(s.got).toEqual(['GET /api/v1/session', 'GET /api/v1/states/E%2010.5/2', `GET ${cloud}`]);
    expect(ahead.pending().sort()).toEqual([cloud, '/api/v1/session', '/api/v1/states/E%2010.5/2'].sort());
  });

  it('answers each path sent ahead once, from what was sent; the app reads the same body', async () => {
    const s = server({ state: { series: 'phantom', index: 0 } });
    const ahead = new AheadFetch(s.fetchFn);
    await sendFirstRequests(ahead);
    const api = new Api(ahead.fetch);
    // The session's body was read by sendFirstRequests (a clone): the app still reads it whole.
    expect(await api.get('/api/v1/session')).toEqual({ state: { series: 'phantom', index: 0 } });
    const cloud = firstCloudPath({ series: 'phantom', index: 0 });
    expect(new TextDecoder().decode(await api.binary(cloud))).toBe(`answer 3 to ${cloud}`);
    expect(s.got.length).toBe(3);  // nothing asked twice
    // Asked again: a new request.
    expect(new TextDecoder().decode(await api.binary(cloud))).toBe(`answer 4 to ${cloud}`);
    expect(ahead.pending()).toEqual(['/api/v1/states/phantom/0']);
  });

  it('never answers a write or a request with a body from what was sent ahead', async () => {
    const s = server({ state: { series: 'phantom', index: 0 } });
    const ahead = new AheadFetch(s.fetchFn);
    await sendFirstRequests(ahead);
    await ahead.fetch('/api/v1/session', { method: 'PUT', body: '{}' });
    expect(s.got.at(-1)).toBe('PUT /api/v1/session');
    expect(ahead.pending()).toContain('/api/v1/session');
  });

  it('sends nothing more for a session without a state, a bad state or a failed session', async () => {
    for (const [session, status] of [[{}, 200], [{ state: { series: 3, index: 0 } }, 200], [{ state: { series: 's', index: 1.5 } }, 200], [{ error: {} }, 401]] as const) {
      const s = server(session, status);
      await sendFirstRequests(new AheadFetch(s.fetchFn));
      expect(s.got).toEqual(['GET /api/v1/session']);
    }
    // A server that does not answer: no throw (the app reports its own request's failure).
    const ahead = new AheadFetch(async () => { throw new TypeError('Failed to fetch'); });
    await expect(sendFirstRequests(ahead)).resolves.toBeUndefined();
    await expect(new Api(ahead.fetch).get('/api/v1/session')).rejects.toThrow(/does not answer/);
  });
});

describe('the cloud bounds', () => {
  it('are three.js own box and sphere, found in typed passes', async () => {
    const { boundsOf, sphereAbout } = await import('../src/lib/scene3d');
    const xyz = new Float32Array(3 * 500);
    let seed = 7;
    for (let i = 0; i < xyz.length; ++i) xyz[i] = ((seed = (seed * 16807) % 2147483647) / 2147483647) * 100 - (i % 3) * 40;
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
    g.computeBoundingBox();
    g.computeBoundingSphere();
    const box = boundsOf(xyz);
    expect(box.min.toArray()).toEqual(g.boundingBox!.min.toArray());
    expect(box.max.toArray()).toEqual(g.boundingBox!.max.toArray());
    const sphere = sphereAbout(box.getCenter(new THREE.Vector3()), xyz);
    expect(sphere.center.toArray()).toEqual(g.boundingSphere!.center.toArray());
    expect(sphere.radius).toBeCloseTo(g.boundingSphere!.radius, 9);
    expect(boundsOf(new Float32Array(0)).isEmpty()).toBe(true);
  });
});
