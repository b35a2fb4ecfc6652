// Curved rays on the GPU by the thesis's method (ch. 5): each pixel's ray follows the ray
// equation through the field (parameters as uniforms) and stops where it passes behind the
// straight view's depth buffer; it then shows the straight view's colour there. Rays that
// reach the ground show it shaded where they land (ground.wgsl); rays that leave show the sky
// toward their final direction (sky.wgsl). Positions are relative to the camera, heights
// absolute.
//
// A stratified field keeps every ray in its vertical plane, so its rays depend on the launch
// elevation alone: `paths` traces one table row per elevation (four per pixel row, as the CPU
// renderer does) through the altitude model and `main` walks each pixel's row turned to the
// pixel's azimuth. Elevations, heights and azimuths are taken in the camera's upright frame
// (`view.up`: the Earth's radial at the camera over a sphere), about which the field is
// symmetric. The Gaussian bumps of a 3D field are exactly zero beyond BUMP_REACH radii
// (here as in the core), so a pixel walks its row until the row comes that near a bump, and
// from there integrates its own ray through the whole field.

// `MarchView` in `blocks.rs`.
struct View {
    camera: Camera,
    field: Field,
    // the path table's first elevation and elevation step (rad)
    first_elevation: f32,
    elevation_step: f32,
    // horizontal distance beyond which nothing in the straight view can be met (m)
    reach_m: f32,
    // columns on the left that show the straight view (the split view)
    straight_columns: f32,
    // table rows, samples per row, RK4 substeps per step in rows and per pixel
    rows: u32,
    samples: u32,
    table_substeps: u32,
    pixel_substeps: u32,
    // the highest point the straight view can meet, above the camera (m)
    top_m: f32,
    // how many times a ray's angular deviation its screen displacement can be, in focal lengths
    corner2: f32,
    // whether `main` writes `aov`
    write_aov: u32,
    pad: u32,
    // the camera's upright frame: up, the rows' horizontal axis, and the axis an azimuth of
    // 90° turns a row to
    up: vec4<f32>,
    east: vec4<f32>,
    north: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var straight_color: texture_2d<f32>;
@group(0) @binding(2) var straight_depth: texture_2d<f32>;
@group(0) @binding(3) var out_color: texture_storage_2d<rgba16float, write>;
// Profile nodes (height, n − 1, dn/dh, the next node's n minus this one's) or layers (base,
// n − 1, 0, 0), then per bump (centre, radius) and (amplitude, 0, 0, 0).
@group(0) @binding(4) var<storage, read> data: array<vec4<f32>>;
// Table rows: (horizontal distance, height above the camera) per sample, and apart, since
// only a ray that meets a bump reads it, v there (horizontal, vertical), in the upright frame.
@group(0) @binding(5) var<storage, read_write> samples: array<vec2<f32>>;
@group(0) @binding(7) var<storage, read_write> velocities: array<vec2<f32>>;
// The nearest straight depth in each TILE × TILE tile of the frame.
@group(0) @binding(8) var<storage, read_write> tiles: array<f32>;
// Per row: sample count, ends on the ground (0/1), final direction (horizontal, vertical);
// then the samples worth walking, the largest angle between a walked sample's direction and
// the launch direction (rad), the largest |height| over them (m), 0.
@group(0) @binding(6) var<storage, read_write> ends: array<vec4<f32>>;
// Per pixel, where `view.write_aov` asks: the camera-space depth of what it shows (m,
// SKY_DEPTH for sky), the straight-view pixel its colour comes from (x, y; −1 where it shows
// no point in front of the camera), and whether that is geometry the depth buffer met (0/1).
@group(0) @binding(9) var<storage, read_write> aov: array<vec4<f32>>;
// The hidden layer: colour and depth of the meshes the ground hides along the straight rays
// (SKY_DEPTH elsewhere).
@group(0) @binding(10) var hidden_color: texture_2d<f32>;
@group(0) @binding(11) var hidden_depth: texture_2d<f32>;
// The sky (sky.wgsl) for rays that leave the scene, and the straight view's block for the
// ground (ground.wgsl) they meet.
@group(0) @binding(12) var sky_map: texture_2d<f32>;
@group(0) @binding(13) var sky_sampler: sampler;
@group(0) @binding(14) var<uniform> straight: StraightView;
// Per table row, its ray between the segments that trace it (`load_row`).
@group(0) @binding(15) var<storage, read_write> rays: array<vec4<f32>>;
// The straight view's shadow maps (sun_shadow.wgsl), for the ground the rays land on.
@group(0) @binding(16) var shadow_map: texture_depth_2d_array;
@group(0) @binding(17) var shadow_sampler: sampler_comparison;
@group(0) @binding(18) var<uniform> shadows: Shadows;

// Where the last `meet` or `color_at` took its colour: straight-view pixel and depth.
var<private> shown_px: vec2<f32>;
var<private> shown_depth: f32;

// A table row's (horizontal, vertical) pair turned to the unit azimuth `a` (east, north
// components): a camera-relative vector.
fn place(a: vec2<f32>, q: vec2<f32>) -> vec3<f32> {
    return (a.x * view.east.xyz + a.y * view.north.xyz) * q.x + view.up.xyz * q.y;
}

// A camera-relative vector's (horizontal along the rows, vertical) pair.
fn in_row(x: vec3<f32>) -> vec2<f32> {
    return vec2<f32>(dot(x, view.east.xyz), dot(x, view.up.xyz));
}

// Table rows are traced in segments of at most SEGMENT schedule steps, one dispatch each
// (`paths_start`, then `paths` until every row has ended, then `paths_end`), each row's ray
// kept in `rays` between them: on lavapipe one invocation through a tabulated model stopped
// after some 1 450 RK4 substeps although its loop's conditions all held.

// The row's ray as `rays` keeps it: position and path length, velocity, and its ground flag
// and layer (ground + 2·layer), with the samples written so far in `ends[2·row].x`.
fn load_row(row: u32) -> Ray {
    let a = rays[2u * row];
    let b = rays[2u * row + 1u];
    let flags = u32(b.w);
    return Ray(a.xyz, b.xyz, a.w, (flags & 1u) == 1u, flags >> 1u);
}

fn store_row(row: u32, r: Ray, count: u32) {
    rays[2u * row] = vec4<f32>(r.x, r.s);
    rays[2u * row + 1u] = vec4<f32>(r.v, f32(select(0u, 1u, r.ground) + 2u * r.layer));
    ends[2u * row].x = f32(count);
}

// The launch elevation of table row `row` (rad).
fn row_elevation(row: u32) -> f32 {
    return view.first_elevation + view.elevation_step * f32(row);
}

@compute @workgroup_size(64)
fn paths_start(@builtin(global_invocation_id) id: vec3<u32>) {
    let row = id.x;
    if row >= view.rows {
        return;
    }
    bump_count = 0u;
    let e = row_elevation(row);
    let r = start(cos(e) * view.east.xyz + sin(e) * view.up.xyz);
    let base = row * view.samples;
    samples[base] = vec2<f32>(0.0, 0.0);
    velocities[base] = in_row(r.v);
    store_row(row, r, 1u);
}

@compute @workgroup_size(64)
fn paths(@builtin(global_invocation_id) id: vec3<u32>) {
    let row = id.x;
    if row >= view.rows {
        return;
    }
    bump_count = 0u;
    substeps = view.table_substeps;
    let base = row * view.samples;
    var r = load_row(row);
    var count = u32(ends[2u * row].x);
    for (var k = 0u; k < SEGMENT && count < view.samples && r.s < view.camera.s_max_m && !r.ground; k++) {
        r = advance(r);
        samples[base + count] = in_row(r.x);
        velocities[base + count] = in_row(r.v);
        count++;
    }
    store_row(row, r, count);
}

@compute @workgroup_size(64)
fn paths_end(@builtin(global_invocation_id) id: vec3<u32>) {
    let row = id.x;
    if row >= view.rows {
        return;
    }
    let base = row * view.samples;
    let r = load_row(row);
    let count = u32(ends[2u * row].x);
    // Chords wholly above the highest point the straight view holds meet nothing (unless a
    // bump could turn the ray back).
    var useful = count;
    while view.field.bumps == 0u && useful > 1u && samples[base + useful - 1u].y > view.top_m && samples[base + useful - 2u].y > view.top_m {
        useful--;
    }
    let e = row_elevation(row);
    var turn = 0.0;
    var high = 0.0;
    for (var i = 1u; i < useful; i++) {
        let q = samples[base + i];
        turn = max(turn, abs(atan2(q.y, q.x) - e));
        high = max(high, abs(q.y));
    }
    ends[2u * row] = vec4<f32>(f32(count), select(0.0, 1.0, r.ground), in_row(r.v));
    ends[2u * row + 1u] = vec4<f32>(f32(useful), turn, high, 0.0);
}

fn tile_count() -> vec2<u32> {
    return (vec2<u32>(u32(view.camera.width), u32(view.camera.height)) + TILE - 1u) / TILE;
}

@compute @workgroup_size(8, 8)
fn nearest(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = tile_count();
    if id.x >= n.x || id.y >= n.y {
        return;
    }
    let size = vec2<u32>(u32(view.camera.width), u32(view.camera.height));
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
    return project_point(view.camera, q);
}

fn inside(p: vec3<f32>) -> bool {
    return p.z > 0.0 && p.x >= 0.0 && p.y >= 0.0 && p.x < view.camera.width && p.y < view.camera.height;
}

// The straight view's colour at pixel `p` (clamped into the frame).
fn color_at(p: vec2<f32>) -> vec4<f32> {
    shown_px = p;
    let c = clamp(vec2<i32>(p), vec2<i32>(0, 0), vec2<i32>(i32(view.camera.width) - 1, i32(view.camera.height) - 1));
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
            let px = vec2<i32>(p.xy);
            let db = textureLoad(straight_depth, px, 0).x;
            if behind(p.z, db) {
                shown_depth = db;
                return color_at(p.xy);
            }
            let dh = textureLoad(hidden_depth, px, 0).x;
            if behind(p.z, dh) {
                shown_depth = dh;
                shown_px = p.xy;
                return textureLoad(hidden_color, px, 0);
            }
        }
    }
    return vec4<f32>(-1.0);
}

// Whether a point at depth `z` lies just behind a surface at depth `d` (the depth test's
// tolerance), where there is one.
fn behind(z: f32, d: f32) -> bool {
    return d < SKY_DEPTH && z >= d * 0.9999 && z <= d * 1.05 + 1.0;
}

// Whether the chord a → b (camera-relative) comes within a bump's reach.
fn near_bump(a: vec3<f32>, b: vec3<f32>) -> bool {
    for (var k = 0u; k < view.field.bumps; k++) {
        let c = data[view.field.nodes + 2u * k];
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
    if f32(id.x) >= view.camera.width || f32(id.y) >= view.camera.height {
        return;
    }
    if f32(id.x) < view.straight_columns {
        textureStore(out_color, vec2<i32>(id.xy), textureLoad(straight_color, vec2<i32>(id.xy), 0));
        return;
    }
    bump_count = view.field.bumps;
    substeps = view.pixel_substeps;
    let d = pixel_direction(view.camera, vec2<f32>(id.xy) + 0.5);
    let rise = dot(d, view.up.xyz);
    let row = u32(clamp(round((asin(clamp(rise, -1.0, 1.0)) - view.first_elevation) / view.elevation_step), 0.0, f32(view.rows - 1u)));
    let across = vec2<f32>(dot(d, view.east.xyz), dot(d, view.north.xyz));
    var a = vec2<f32>(0.0, 1.0);
    if dot(across, across) > 1e-12 {
        a = normalize(across);
    }
    let base = row * view.samples;
    let end = ends[2u * row];
    let count = u32(end.x);
    let walked = ends[2u * row + 1u];
    let useful = u32(walked.x);
    // Where the row comes within reach of a bump (the sample before), if it does: the walk
    // stops there.
    var handover = -1;
    var walk = useful;
    if view.field.bumps > 0u {
        var p = vec3<f32>(0.0);
        for (var i = 1u; i < count; i++) {
            let np = place(a, samples[base + i]);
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
    let near = 0.9999 * nearest_within(id.xy, view.camera.focal_px * tan(walked.y) * view.corner2 + 1.0);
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
    var x = place(a, samples[base + first - 1u]);
    // Horizontal distance only grows in a stratified field, so past the reach nothing more
    // can be met.
    for (var i = first; i < walk && samples[base + i - 1u].x <= view.reach_m; i++) {
        let nx = place(a, samples[base + i]);
        color = meet(x, nx);
        if color.x >= 0.0 {
            break;
        }
        x = nx;
    }
    var last = place(a, samples[base + count - 1u]);
    var heading = place(a, end.zw);
    var ground = end.y > 0.5;
    if handover >= 0 && color.x < 0.0 {
        // The ray's own path from there, through the whole field.
        var r = start(d);
        if handover > 0 {
            let p = samples[base + u32(handover)];
            let v = velocities[base + u32(handover)];
            r = Ray(place(a, p), place(a, v), 0.0, false, 0u);
            for (var k = 0; k < handover; k++) {
                r.s += step_length(r.s);
            }
        }
        for (var i = 0u; i < MAX_STEPS && r.s < view.camera.s_max_m && !r.ground; i++) {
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
    let met = color.x >= 0.0;
    let down = normalize(heading);
    if !met && !ground && down.y < 0.0 && view.field.radius_m == 0.0 && view.field.ground == 1u
        && straight.ground != GROUND_NONE {
        // Left the traced box heading down: it still meets the flat Earth's plane beyond,
        // straight on (the CPU's `Renderer::trace`).
        let y = straight.camera.position.y + last.y;
        if y > 0.0 {
            last += down * (y / -down.y);
            ground = true;
        }
    }
    if !met {
        if ground {
            // Shaded where it lands, seen along the ray's final direction, as the CPU's
            // `Renderer::shaded` does: beyond the straight horizon the straight view holds
            // nearer ground at that pixel, and the water's mirror turns with the direction.
            let p = project(last);
            shown_depth = p.z;
            shown_px = p.xy;
            let landed = straight.camera.position.xyz + last;
            sun_seen = sun_seen_at(landed, vec3<f32>(0.0, 1.0, 0.0));
            color = ground_seen(landed, normalize(heading), length(last));
        } else {
            // Left the scene: the sky toward the final direction, as the CPU shades it (the
            // straight view may have the ground or a mesh there: the sun below the horizon
            // that refraction lifts into view).
            let p = project(normalize(heading) * 1.0e6);
            shown_depth = SKY_DEPTH;
            shown_px = p.xy;
            color = radiance_out(sky(straight.sky, normalize(heading)));
            if p.z <= 0.0 {
                shown_px = vec2<f32>(-1.0);
            }
        }
    }
    textureStore(out_color, vec2<i32>(id.xy), vec4<f32>(color.xyz, 1.0));
    if view.write_aov != 0u {
        aov[id.y * u32(view.camera.width) + id.x] = vec4<f32>(shown_depth, shown_px, select(0.0, 1.0, met));
    }
}
