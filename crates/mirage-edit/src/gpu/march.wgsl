// Curved rays on the GPU by the thesis's method (ch. 5): each pixel's ray follows the ray
// equation through the field (parameters as uniforms) and stops where it passes behind the
// straight view's depth buffer; it then shows the straight view's colour there. Rays that
// reach the ground take the ground's colour where the straight view sees it; rays that leave
// show the straight view toward their final direction. Positions are relative to the camera,
// heights absolute.
//
// A stratified field keeps every ray in its vertical plane, so its rays depend on the launch
// elevation alone: `paths` traces one table row per elevation (four per pixel row, as the CPU
// renderer does) through the altitude model and `main` walks each pixel's row turned to the
// pixel's azimuth. The Gaussian bumps of a 3D field are exactly zero beyond √80 radii (here
// as in the core), so a pixel walks its row until the row comes that near a bump, and from
// there integrates its own ray through the whole field.

struct View {
    camera: Camera,
    // model (0 logistic, 1 APM hydrostatic, 2 APM constant pressure, 3 gradient, 4 profile,
    // 5 layered), ground (0/1), profile nodes or layers at the start of `data`, bumps after
    model: vec4<u32>,
    p0: vec4<f32>,
    p1: vec4<f32>,
    // path table: first elevation (rad), elevation step (rad), horizontal distance beyond
    // which nothing in the straight view can be met (m), first curved column
    table: vec4<f32>,
    // table rows, samples per row, RK4 substeps per step in rows, and per pixel
    counts: vec4<u32>,
    // the highest point the straight view can meet, above the camera (m); how many times a
    // ray's angular deviation its screen displacement can be, in focal lengths; 0, 0
    extent: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var straight_color: texture_2d<f32>;
@group(0) @binding(2) var straight_depth: texture_2d<f32>;
@group(0) @binding(3) var out_color: texture_storage_2d<rgba8unorm, write>;
// Profile nodes (height, n − 1, dn/dh, 0) or layers (base, n − 1, 0, 0), then per bump
// (centre, radius) and (amplitude, 0, 0, 0).
@group(0) @binding(4) var<storage, read> data: array<vec4<f32>>;
// Table rows: (horizontal distance, height above the camera) per sample, and apart, since
// only a ray that meets a bump reads it, v there (horizontal, vertical).
@group(0) @binding(5) var<storage, read_write> samples: array<vec2<f32>>;
@group(0) @binding(7) var<storage, read_write> velocities: array<vec2<f32>>;
// The nearest straight depth in each TILE × TILE tile of the frame.
@group(0) @binding(8) var<storage, read_write> tiles: array<f32>;
// Per row: sample count, ends on the ground (0/1), final direction (horizontal, vertical);
// then the samples worth walking, the largest angle between a walked sample's direction and
// the launch direction (rad), the largest |height| over them (m), 0.
@group(0) @binding(6) var<storage, read_write> ends: array<vec4<f32>>;

const G_M_OVER_R: f32 = 0.034163195;
const GLADSTONE_DALE: f32 = 8.33254e-7; // (n − 1)·T/P at 288.15 K, 101 325 Pa
const P_REF: f32 = 101325.0;
const MAX_STEPS: u32 = 4096u;
// Beyond √80 radii a bump adds nothing (`Bump::index_and_gradient` cuts there too).
const BUMP_REACH: f32 = 8.9442719;
const TILE: u32 = 16u;
// Farthest a pixel looks for the nearest depth it could meet, in tiles either side.
const TILE_REACH: i32 = 4;

// What the entry point evaluates: the bumps (none in table rows), and RK4 substeps per step.
var<private> bump_count: u32;
var<private> substeps: u32;

fn sigmoid(z: f32) -> f32 {
    if z >= 0.0 {
        return 1.0 / (1.0 + exp(-z));
    }
    let e = exp(z);
    return e / (1.0 + e);
}

// f_logistic(L, k, x0, x) and its derivative in x (thesis Eq. 4.3).
fn logistic(l: f32, k: f32, x0: f32, x: f32) -> vec2<f32> {
    let s = sigmoid((x - x0) / k);
    return vec2<f32>(l * s, l * s * (1.0 - s) / k);
}

// The PCHIP profile through the nodes, extended linearly beyond them, as the core does.
fn profile(h: f32) -> vec2<f32> {
    let first = data[0];
    let last = data[view.model.z - 1u];
    if h <= first.x {
        return vec2<f32>(first.y + first.z * (h - first.x), first.z);
    }
    if h >= last.x {
        return vec2<f32>(last.y + last.z * (h - last.x), last.z);
    }
    var lo = 0u;
    var hi = view.model.z - 1u;
    while hi - lo > 1u {
        let mid = (lo + hi) / 2u;
        if data[mid].x <= h {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let a = data[lo];
    let b = data[hi];
    let dh = b.x - a.x;
    let t = (h - a.x) / dh;
    let t2 = t * t;
    let t3 = t2 * t;
    let m0 = a.z * dh;
    let m1 = b.z * dh;
    let n = (2.0 * t3 - 3.0 * t2 + 1.0) * a.y + (t3 - 2.0 * t2 + t) * m0 + (3.0 * t2 - 2.0 * t3) * b.y + (t3 - t2) * m1;
    let dn = ((6.0 * t2 - 6.0 * t) * a.y + (3.0 * t2 - 4.0 * t + 1.0) * m0 + (6.0 * t - 6.0 * t2) * b.y + (3.0 * t2 - 2.0 * t) * m1) / dh;
    return vec2<f32>(n, dn);
}

// Which layer holds height h: the number of interfaces (bases above the lowest) at or below it.
fn layer_at(h: f32) -> u32 {
    var k = 0u;
    for (var i = 1u; i < view.model.z; i++) {
        if data[i].x <= h {
            k = i;
        }
    }
    return k;
}

// n(h) − 1 and dn/dh of the altitude model.
fn altitude(h: f32) -> vec2<f32> {
    let p0 = view.p0;
    let p1 = view.p1;
    switch view.model.x {
        case 0u: {
            let norm = abs(p0.x) + abs(p0.y) + abs(p0.z);
            if norm == 0.0 {
                return vec2<f32>(0.0, 0.0);
            }
            let bg = logistic(p0.x, p1.x, 0.0, h);
            let inv = logistic(p0.y, -p1.y, p0.w, h);
            let hs = logistic(p0.z, p1.z, 0.0, h);
            return (bg + inv + hs) * (p1.w / norm);
        }
        case 3u: {
            let n = sqrt(p0.x * p0.x + p0.y * h);
            return vec2<f32>(n - 1.0, p0.y / (2.0 * n));
        }
        case 4u: {
            return profile(h);
        }
        case 5u: {
            return vec2<f32>(data[layer_at(h)].y, 0.0);
        }
        default: {
            // APM: T0, r_T, ΔT_inv, h_ciso, a, ΔT_hotspot, h_hotspot, d0.
            let s = sigmoid((p0.w - h) / p1.x);
            let hot = p1.y * exp(-(h - p1.z) / p1.w);
            let t = p0.x + p0.y * h + p0.z * s - p0.z + hot;
            let dt = p0.y - p0.z * s * (1.0 - s) / p1.x - hot / p1.w;
            var pr = P_REF;
            var dpr = 0.0;
            if view.model.x == 1u {
                let tb = p0.x + p0.y * h;
                if abs(p0.y) > 1e-12 {
                    pr = P_REF * pow(tb / p0.x, -G_M_OVER_R / p0.y);
                } else {
                    pr = P_REF * exp(-h * G_M_OVER_R / p0.x);
                }
                dpr = -pr * G_M_OVER_R / tb;
            }
            return vec2<f32>(GLADSTONE_DALE * pr / t, GLADSTONE_DALE * (dpr / t - pr * dt / (t * t)));
        }
    }
}

// n − 1 and ∇n at a camera-relative point: the altitude model plus the Gaussian bumps.
fn field(x: vec3<f32>) -> vec4<f32> {
    let p = view.camera.position.xyz + x;
    let m = altitude(p.y);
    var out = vec4<f32>(m.x, 0.0, m.y, 0.0);
    for (var b = 0u; b < bump_count; b++) {
        let c = data[view.model.z + 2u * b];
        let r2 = c.w * c.w;
        let d = p - c.xyz;
        let q = dot(d, d) / r2;
        if q <= 80.0 {
            let dn = data[view.model.z + 2u * b + 1u].x * exp(-0.5 * q);
            out += vec4<f32>(dn, d * (-dn / r2));
        }
    }
    return out;
}

// A ray's state: position, v = n·direction, path length, whether it ended on the ground, and
// its layer (layered fields only).
struct Ray {
    x: vec3<f32>,
    v: vec3<f32>,
    s: f32,
    ground: bool,
    layer: u32,
};

fn start(d: vec3<f32>) -> Ray {
    return Ray(vec3<f32>(0.0), d * (1.0 + field(vec3<f32>(0.0)).x), 0.0, false, layer_at(view.camera.position.y));
}

// The step schedule: about 5 % of the distance travelled (1 to 500 m), so a step moves the
// ray's depth by about the depth test's tolerance.
fn step_length(s: f32) -> f32 {
    return min(clamp(0.05 * s + 1.0, 1.0, 500.0), view.camera.size.w - s);
}

struct Rate {
    dx: vec3<f32>,
    dv: vec3<f32>,
};

// The ray equation: dx/ds = v/n, dv/ds = ∇n.
fn rate(x: vec3<f32>, v: vec3<f32>) -> Rate {
    let f = field(x);
    return Rate(v / (1.0 + f.x), f.yzw);
}

// One step along the schedule in `substeps` RK4 substeps; a substep that crosses the ground
// ends on it.
fn advance_smooth(r: Ray) -> Ray {
    let h = step_length(r.s) / f32(substeps);
    var out = r;
    for (var i = 0u; i < substeps; i++) {
        let x = out.x;
        let v = out.v;
        let k1 = rate(x, v);
        let k2 = rate(x + k1.dx * (0.5 * h), v + k1.dv * (0.5 * h));
        let k3 = rate(x + k2.dx * (0.5 * h), v + k2.dv * (0.5 * h));
        let k4 = rate(x + k3.dx * h, v + k3.dv * h);
        out.x = x + (k1.dx + 2.0 * k2.dx + 2.0 * k3.dx + k4.dx) * (h / 6.0);
        out.v = v + (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv) * (h / 6.0);
        out.s += h;
        if view.model.y == 1u && view.camera.position.y + out.x.y < 0.0 {
            let t = clamp((view.camera.position.y + x.y) / (x.y - out.x.y), 0.0, 1.0);
            out.x = mix(x, out.x, t);
            out.s -= h * (1.0 - t);
            out.ground = true;
            break;
        }
    }
    return out;
}

// One schedule step through constant-index layers, as the core traces them: straight within a
// layer; at an interface the horizontal part of v is kept (Snell) or, where the next layer
// cannot hold it, the vertical part flips (total internal reflection).
fn advance_layered(r: Ray) -> Ray {
    var out = r;
    let h = step_length(r.s);
    var left = h;
    for (var k = 0; k < 64 && left > 0.0; k++) {
        let m = data[out.layer].y;
        let dir = out.v / (1.0 + m);
        let y = view.camera.position.y + out.x.y;
        var t = left;
        var next = -1;
        var ground = false;
        if dir.y > 0.0 && out.layer + 1u < view.model.z {
            let tb = (data[out.layer + 1u].x - y) / dir.y;
            if tb < t {
                t = tb;
                next = i32(out.layer) + 1;
            }
        }
        if dir.y < 0.0 {
            if out.layer > 0u {
                let tb = (data[out.layer].x - y) / dir.y;
                if tb < t {
                    t = tb;
                    next = i32(out.layer) - 1;
                }
            }
            if view.model.y == 1u && -y / dir.y < t {
                t = -y / dir.y;
                next = -1;
                ground = true;
            }
        }
        t = max(t, 0.0);
        out.x += dir * t;
        left -= t;
        if ground {
            out.ground = true;
            break;
        }
        if next < 0 {
            break;
        }
        let m2 = data[u32(next)].y;
        // n2² − |v_horizontal|², kept in differences of n − 1 for f32.
        let q = (m2 - m) * (2.0 + m + m2) + out.v.y * out.v.y;
        if q > 0.0 {
            out.v.y = sign(out.v.y) * sqrt(q);
            out.layer = u32(next);
        } else {
            out.v.y = -out.v.y;
        }
    }
    out.s = r.s + h - left;
    return out;
}

fn advance(r: Ray) -> Ray {
    if view.model.x == 5u {
        return advance_layered(r);
    }
    return advance_smooth(r);
}

@compute @workgroup_size(64)
fn paths(@builtin(global_invocation_id) id: vec3<u32>) {
    let row = id.x;
    if row >= view.counts.x {
        return;
    }
    bump_count = 0u;
    substeps = view.counts.z;
    let e = view.table.x + view.table.y * f32(row);
    let base = row * view.counts.y;
    var r = start(vec3<f32>(cos(e), sin(e), 0.0));
    samples[base] = vec2<f32>(0.0, 0.0);
    velocities[base] = r.v.xy;
    var count = 1u;
    while count < view.counts.y && r.s < view.camera.size.w && !r.ground {
        r = advance(r);
        samples[base + count] = r.x.xy;
        velocities[base + count] = r.v.xy;
        count++;
    }
    // Chords wholly above the highest point the straight view holds meet nothing (unless a
    // bump could turn the ray back).
    var useful = count;
    while view.model.w == 0u && useful > 1u && samples[base + useful - 1u].y > view.extent.x && samples[base + useful - 2u].y > view.extent.x {
        useful--;
    }
    var turn = 0.0;
    var high = 0.0;
    for (var i = 1u; i < useful; i++) {
        let q = samples[base + i];
        turn = max(turn, abs(atan2(q.y, q.x) - e));
        high = max(high, abs(q.y));
    }
    ends[2u * row] = vec4<f32>(f32(count), select(0.0, 1.0, r.ground), r.v.x, r.v.y);
    ends[2u * row + 1u] = vec4<f32>(f32(useful), turn, high, 0.0);
}

fn tile_count() -> vec2<u32> {
    return (vec2<u32>(view.camera.size.xy) + TILE - 1u) / TILE;
}

@compute @workgroup_size(8, 8)
fn nearest(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = tile_count();
    if id.x >= n.x || id.y >= n.y {
        return;
    }
    let size = vec2<u32>(view.camera.size.xy);
    var m = SKY_DEPTH;
    for (var y = id.y * TILE; y < min(size.y, id.y * TILE + TILE); y++) {
        for (var x = id.x * TILE; x < min(size.x, id.x * TILE + TILE); x++) {
            m = min(m, textureLoad(straight_depth, vec2<u32>(x, y), 0).x);
        }
    }
    tiles[id.y * n.x + id.x] = m;
}

// The nearest straight depth within `reach` pixels of pixel `p`, or 0 where that is further
// than the tiles looked at.
fn nearest_within(p: vec2<u32>, reach: f32) -> f32 {
    let k = i32(ceil(reach / f32(TILE)));
    if k > TILE_REACH {
        return 0.0;
    }
    let n = vec2<i32>(tile_count());
    let t = vec2<i32>(p / TILE);
    var m = SKY_DEPTH;
    for (var y = max(t.y - k, 0); y <= min(t.y + k, n.y - 1); y++) {
        for (var x = max(t.x - k, 0); x <= min(t.x + k, n.x - 1); x++) {
            m = min(m, tiles[y * n.x + x]);
        }
    }
    return m;
}

// Pixel coordinates of a camera-relative point (x, y) and its depth (z), z ≤ 0 behind.
fn project(q: vec3<f32>) -> vec3<f32> {
    let z = dot(q, view.camera.forward.xyz);
    let k = view.camera.size.z / max(z, 1e-6);
    return vec3<f32>(0.5 * view.camera.size.x + k * dot(q, view.camera.right.xyz), 0.5 * view.camera.size.y - k * dot(q, view.camera.up.xyz), z);
}

fn inside(p: vec3<f32>) -> bool {
    return p.z > 0.0 && p.x >= 0.0 && p.y >= 0.0 && p.x < view.camera.size.x && p.y < view.camera.size.y;
}

fn color_at(p: vec2<f32>) -> vec4<f32> {
    let c = clamp(vec2<i32>(p), vec2<i32>(0, 0), vec2<i32>(i32(view.camera.size.x) - 1, i32(view.camera.size.y) - 1));
    return textureLoad(straight_color, c, 0);
}

// Walks the chord a → b in steps of about a pixel, looking for the straight view's surface
// behind it; its colour, or −1 where there is none.
fn meet(a: vec3<f32>, b: vec3<f32>) -> vec4<f32> {
    let pa = project(a);
    let pb = project(b);
    // A chord from the camera itself has no screen position to start from; its end suffices.
    var pieces = 1u;
    if pa.z > 1e-3 {
        pieces = clamp(u32(ceil(distance(pa.xy, pb.xy))), 1u, 64u);
    }
    for (var j = 1u; j <= pieces; j++) {
        let p = project(mix(a, b, f32(j) / f32(pieces)));
        if inside(p) {
            let db = textureLoad(straight_depth, vec2<i32>(p.xy), 0).x;
            if db < SKY_DEPTH && p.z >= db * 0.9999 && p.z <= db * 1.05 + 1.0 {
                return color_at(p.xy);
            }
        }
    }
    return vec4<f32>(-1.0);
}

// Whether the chord a → b (camera-relative) comes within a bump's reach.
fn near_bump(a: vec3<f32>, b: vec3<f32>) -> bool {
    for (var k = 0u; k < view.model.w; k++) {
        let c = data[view.model.z + 2u * k];
        let p = c.xyz - view.camera.position.xyz;
        let ab = b - a;
        let t = clamp(dot(p - a, ab) / max(dot(ab, ab), 1e-20), 0.0, 1.0);
        if distance(p, a + ab * t) < BUMP_REACH * c.w {
            return true;
        }
    }
    return false;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if f32(id.x) >= view.camera.size.x || f32(id.y) >= view.camera.size.y {
        return;
    }
    if f32(id.x) < view.table.w {
        textureStore(out_color, vec2<i32>(id.xy), textureLoad(straight_color, vec2<i32>(id.xy), 0));
        return;
    }
    bump_count = view.model.w;
    substeps = view.counts.w;
    let d = pixel_direction(view.camera, vec2<f32>(id.xy) + 0.5);
    let row = u32(clamp(round((asin(clamp(d.y, -1.0, 1.0)) - view.table.x) / view.table.y), 0.0, f32(view.counts.x - 1u)));
    let across = vec2<f32>(d.x, d.z);
    var a = vec2<f32>(0.0, 1.0);
    if dot(across, across) > 1e-12 {
        a = normalize(across);
    }
    let base = row * view.counts.y;
    let end = ends[2u * row];
    let count = u32(end.x);
    let walked = ends[2u * row + 1u];
    let useful = u32(walked.x);
    // Where the row comes within reach of a bump (the sample before), if it does: the walk
    // stops there.
    var handover = -1;
    var walk = useful;
    if view.model.w > 0u {
        var p = vec3<f32>(0.0);
        for (var i = 1u; i < count; i++) {
            let q = samples[base + i];
            let np = vec3<f32>(a.x * q.x, q.y, a.y * q.x);
            if near_bump(p, np) {
                handover = i32(i) - 1;
                walk = min(walk, i);
                break;
            }
            p = np;
        }
    }
    // The ray's screen position strays from the pixel by at most its turn, so it can meet no
    // depth nearer than the nearest around the pixel, and a point's depth is at most its
    // distance: skip the samples nearer than that (horizontal distance only grows).
    let near = 0.9999 * nearest_within(id.xy, view.camera.size.z * tan(walked.y) * view.extent.y + 1.0);
    var first = 1u;
    if near >= SKY_DEPTH * 0.5 {
        first = walk;
    } else if near > 0.0 {
        let floor2 = near * near - walked.z * walked.z;
        var lo = 1u;
        var hi = walk;
        while lo < hi {
            let mid = (lo + hi) / 2u;
            let r = samples[base + mid].x;
            if r * r < floor2 {
                lo = mid + 1u;
            } else {
                hi = mid;
            }
        }
        first = lo;
    }
    var color = vec4<f32>(-1.0);
    let q0 = samples[base + first - 1u];
    var x = vec3<f32>(a.x * q0.x, q0.y, a.y * q0.x);
    // Horizontal distance only grows in a stratified field, so past the reach nothing more
    // can be met.
    for (var i = first; i < walk && x.x * a.x + x.z * a.y <= view.table.z; i++) {
        let q = samples[base + i];
        let nx = vec3<f32>(a.x * q.x, q.y, a.y * q.x);
        color = meet(x, nx);
        if color.x >= 0.0 {
            break;
        }
        x = nx;
    }
    let q = samples[base + count - 1u];
    var last = vec3<f32>(a.x * q.x, q.y, a.y * q.x);
    var heading = vec3<f32>(a.x * end.z, end.w, a.y * end.z);
    var ground = end.y > 0.5;
    if handover >= 0 && color.x < 0.0 {
        // The ray's own path from there, through the whole field.
        var r = start(d);
        if handover > 0 {
            let p = samples[base + u32(handover)];
            let v = velocities[base + u32(handover)];
            r = Ray(vec3<f32>(a.x * p.x, p.y, a.y * p.x), vec3<f32>(a.x * v.x, v.y, a.y * v.x), 0.0, false, 0u);
            for (var k = 0; k < handover; k++) {
                r.s += step_length(r.s);
            }
        }
        for (var i = 0u; i < MAX_STEPS && r.s < view.camera.size.w && !r.ground; i++) {
            let next = advance(r);
            color = meet(r.x, next.x);
            r = next;
            if color.x >= 0.0 {
                break;
            }
        }
        last = r.x;
        heading = r.v;
        ground = r.ground;
    }
    if color.x < 0.0 {
        if ground {
            color = color_at(project(last).xy);
        } else {
            // Left the scene: the straight view toward the final direction.
            color = color_at(project(normalize(heading) * 1.0e6).xy);
        }
    }
    textureStore(out_color, vec2<i32>(id.xy), vec4<f32>(color.xyz, 1.0));
}
