// Copies the cached wall (drawn by wall.wgsl only when the camera moves) into the frame.
@group(1) @binding(0) var cache: texture_2d<f32>;

struct VsOut {
    @builtin(position) pos: vec4<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VsOut {
    var out: VsOut;
    out.pos = fullscreen(i);
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    return textureLoad(cache, vec2<i32>(in.pos.xy), 0);
}
