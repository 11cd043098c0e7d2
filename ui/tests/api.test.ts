import { describe, expect, it } from 'vitest';
import { Api, ApiError, errorFromResponse, landmarkPosition, populateCount, statePath } from '../src/lib/api';

function respond(status: number, body: string, headers: Record<string, string> = {}) {
  return async () => new Response(body, { status, headers });
}

describe('errorFromResponse', () => {
  it('reads the server JSON error: message, code, where, expected', () => {
    const e = errorFromResponse(400, 'Bad Request', JSON.stringify({
      error: { code: 'invalid_argument', where: 'request body#/radius_um', what: 'not positive', expected: 'a radius > 0 µm', message: 'request body#/radius_um: not positive (expected a radius > 0 µm)' },
    }));
    expect(e).toBeInstanceOf(ApiError);
    expect(e.status).toBe(400);
    expect(e.code).toBe('invalid_argument');
    expect(e.where).toBe('request body#/radius_um');
    expect(e.expected).toBe('a radius > 0 µm');
    expect(e.message).toMatch(/radius_um: not positive/);
  });

  it('builds a message from where and what when message is missing; unknown codes map to unknown', () => {
    const e = errorFromResponse(404, 'Not Found', JSON.stringify({ error: { code: 'teapot', where: 'state s/3', what: 'no such state' } }));
    expect(e.message).toBe('state s/3: no such state');
    expect(e.code).toBe('unknown');
  });

  it('says how to sign in on 401/403 without a JSON body', () => {
    const e = errorFromResponse(401, 'Unauthorized', 'no token');
    expect(e.code).toBe('unauthorised');
    expect(e.message).toMatch(/\?token=/);
  });

  it('keeps a non-JSON body short', () => {
    const e = errorFromResponse(502, 'Bad Gateway', 'x'.repeat(1000));
    expect(e.code).toBe('unknown');
    expect(e.message.length).toBeLessThan(260);
  });
});

describe('Api', () => {
  it('sends JSON bodies and parses JSON answers', async () => {
    let seen: { input: string; init?: RequestInit } | null = null;
    const api = new Api(async (input, init) => {
      seen = { input, init };
      return new Response('{"job":"job-1"}', { status: 202 });
    });
    const r = await api.post<{ job: string }>('/api/v1/import', { path: '/d', series: 's', index: 0 });
    expect(r.job).toBe('job-1');
    expect(seen!.init?.method).toBe('POST');
    expect(JSON.parse(seen!.init?.body as string)).toEqual({ path: '/d', series: 's', index: 0 });
    expect((seen!.init?.headers as Record<string, string>)['Content-Type']).toBe('application/json');
  });

  it('throws the typed error of a JSON error answer', async () => {
    const api = new Api(respond(409, '{"error":{"code":"conflict","message":"a run of this name exists"}}'));
    await expect(api.post('/api/v1/runs', {})).rejects.toMatchObject({ name: 'ApiError', status: 409, code: 'conflict', message: 'a run of this name exists' });
  });

  it('turns a failed fetch into a network error', async () => {
    const api = new Api(async () => { throw new TypeError('Failed to fetch'); });
    await expect(api.get('/api/v1/project')).rejects.toMatchObject({ code: 'network' });
  });

  it('adds query parameters and reads binary with progress', async () => {
    let url = '';
    const api = new Api(async (input) => {
      url = input;
      return new Response(new Uint8Array([1, 2, 3, 4]), { status: 200, headers: { 'Content-Length': '4' } });
    });
    const fractions: number[] = [];
    const b = await api.binary('/x', (f) => fractions.push(f));
    expect(Array.from(new Uint8Array(b))).toEqual([1, 2, 3, 4]);
    expect(fractions[fractions.length - 1]).toBe(1);
    await api.get('/api/v1/browse', { path: '/a b', skip: undefined }).catch(() => {});
    expect(url).toBe('/api/v1/browse?path=%2Fa+b');
  });
});

describe('addressing and shapes', () => {
  it('percent-encodes the series of STATE', () => {
    expect(statePath({ series: 'chick a/b', index: 2 }, '/cloud')).toBe('/api/v1/states/chick%20a%2Fb/2/cloud');
  });
  it('reads a landmark position from points_um[0]', () => {
    expect(landmarkPosition({ id: 1, label: 'a', visible: true, points_um: [[1, 2, 3], [4, 5, 6]] })).toEqual([1, 2, 3]);
    expect(landmarkPosition({ id: 1, label: 'a', visible: true, points_um: [] })).toBeNull();
  });
  it('counts populate cells from the count or the preview_cells list', () => {
    expect(populateCount({ selection: 's', cells: 5, per_type: {} })).toBe(5);
    expect(populateCount({ selection: 's', cells: 1, per_type: {}, preview_cells: [{ type: 'a', position_um: [0, 0, 0] }] })).toBe(1);
  });
});
