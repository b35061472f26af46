// Shared by every shader: the frame's globals and colour helpers.
struct Globals {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    viewport: vec2<f32>,
    px_per_unit: f32,
    time: f32,
    bounds_min: vec2<f32>,
    bounds_max: vec2<f32>,
    wind: vec2<f32>,
    pad: vec2<f32>,
    // x, top, bottom, width
    waterfall: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;

fn to_linear(c: vec3<f32>) -> vec3<f32> {
    return pow(max(c, vec3<f32>(0.0)), vec3<f32>(2.2));
}

fn clip(p: vec2<f32>) -> vec4<f32> {
    return g.view_proj * vec4<f32>(p, 0.0, 1.0);
}

fn hash1(n: f32) -> f32 {
    return fract(sin(n * 12.9898 + 78.233) * 43758.5453);
}

// One triangle covering the screen, for full-screen passes.
fn fullscreen(i: u32) -> vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}
