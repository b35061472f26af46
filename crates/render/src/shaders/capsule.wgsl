// Capsules, discs and rings, anti-aliased by their signed distance.
struct Inst {
    @location(0) a: vec2<f32>,
    @location(1) b: vec2<f32>,
    // radius (world), extra radius (pixels), ring width (world; 0 = filled)
    @location(2) shape: vec3<f32>,
    @location(3) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) local: vec2<f32>,
    // length, radius, ring width
    @location(1) dims: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, inst: Inst) -> VsOut {
    let upp = 1.0 / g.px_per_unit;
    let r = inst.shape.x + inst.shape.y * upp;
    let pad = 1.5 * upp;
    let d = inst.b - inst.a;
    let len = length(d);
    var axis = vec2<f32>(1.0, 0.0);
    if (len > 1e-6) {
        axis = d / len;
    }
    let perp = vec2<f32>(-axis.y, axis.x);
    let corner = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    )[vi];
    let along = mix(-r - pad, len + r + pad, corner.x);
    let across = mix(-r - pad, r + pad, corner.y);
    let world = inst.a + axis * along + perp * across;
    var out: VsOut;
    out.pos = clip(world);
    out.local = vec2<f32>(along, across);
    out.dims = vec3<f32>(len, r, inst.shape.z);
    out.color = inst.color;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let q = vec2<f32>(in.local.x - clamp(in.local.x, 0.0, in.dims.x), in.local.y);
    let dist = length(q);
    var sdf = dist - in.dims.y;
    if (in.dims.z > 0.0) {
        let w = in.dims.z * 0.5;
        sdf = abs(dist - (in.dims.y - w)) - w;
    }
    let alpha = clamp(0.5 - sdf * g.px_per_unit, 0.0, 1.0) * in.color.a;
    if (alpha <= 0.0) {
        discard;
    }
    return vec4<f32>(to_linear(in.color.rgb), alpha);
}
