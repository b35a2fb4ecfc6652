// The meshes' materials and their textures, as the straight view and the texture probe bind
// them (mirage-render's `mesh::Material` and `mesh::Texture`).

struct Material {
    // base colour (xyz), roughness (w)
    color: vec4<f32>,
    // first texel in `texels`, width, height, has a texture (0/1)
    texture: vec4<u32>,
    // metallic (x)
    params: vec4<f32>,
};

@group(0) @binding(3) var<storage, read> materials: array<Material>;
// Linear RGB texels as two packed f16 pairs (rg, b0).
@group(0) @binding(4) var<storage, read> texels: array<vec2<u32>>;

fn texel(m: Material, i: i32, j: i32) -> vec3<f32> {
    let w = i32(m.texture.y);
    let h = i32(m.texture.z);
    let x = ((i % w) + w) % w;
    let y = ((j % h) + h) % h;
    let t = texels[m.texture.x + u32(y * w + x)];
    return vec3<f32>(unpack2x16float(t.x), unpack2x16float(t.y).x);
}

// Bilinear with wrapping, as `mirage_render::mesh::Texture::sample`.
fn sample(m: Material, uv: vec2<f32>) -> vec3<f32> {
    let st = (uv - floor(uv)) * vec2<f32>(f32(m.texture.y), f32(m.texture.z)) - 0.5;
    let s0 = floor(st);
    let fr = st - s0;
    let i = i32(s0.x);
    let j = i32(s0.y);
    let top = mix(texel(m, i, j), texel(m, i + 1, j), fr.x);
    let bottom = mix(texel(m, i, j + 1), texel(m, i + 1, j + 1), fr.x);
    return mix(top, bottom, fr.y);
}
