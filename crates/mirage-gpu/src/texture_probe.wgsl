// Texture sampling (texture.wgsl's `sample`) at given coordinates, for checking it against
// the CPU renderer's `mesh::Texture::sample`: per point the material and (u, v).

@group(0) @binding(5) var<storage, read> uvs: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> sampled: array<vec4<f32>>;

@compute @workgroup_size(64)
fn sample_points(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&sampled) {
        return;
    }
    let p = uvs[i];
    sampled[i] = vec4<f32>(sample(materials[u32(p.x)], p.yz), 0.0);
}
