// Model instances: a glTF mesh placed by an affine frame, shaded by its vertex shade.
struct Vert {
    @location(0) pos: vec2<f32>,
    @location(1) shade: f32,
};

struct Inst {
    @location(2) origin: vec2<f32>,
    @location(3) x_axis: vec2<f32>,
    @location(4) y_axis: vec2<f32>,
    @location(5) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(v: Vert, inst: Inst) -> VsOut {
    let world = inst.origin + inst.x_axis * v.pos.x + inst.y_axis * v.pos.y;
    var out: VsOut;
    out.pos = clip(world);
    out.color = vec4<f32>(inst.color.rgb * v.shade, inst.color.a);
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    return vec4<f32>(to_linear(in.color.rgb), in.color.a);
}
