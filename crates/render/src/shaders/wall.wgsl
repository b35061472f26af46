// The wall: a rock surface from layered value noise, lit from the top left, with the
// waterfall's wet streak; darker beyond the wall's bounds.
struct VsOut {
    @builtin(position) pos: vec4<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VsOut {
    var out: VsOut;
    out.pos = fullscreen(i);
    return out;
}

fn h2(p: vec2<f32>) -> f32 {
    let q = fract(p * vec2<f32>(0.1031, 0.1030));
    let r = q + dot(q, q.yx + 33.33);
    return fract((r.x + r.y) * r.x);
}

fn noise(p: vec2<f32>) -> f32 {
    let i = floor(p);
    let f = fract(p);
    let u = f * f * (3.0 - 2.0 * f);
    let a = h2(i);
    let b = h2(i + vec2<f32>(1.0, 0.0));
    let c = h2(i + vec2<f32>(0.0, 1.0));
    let d = h2(i + vec2<f32>(1.0, 1.0));
    return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}

fn fbm(p0: vec2<f32>) -> f32 {
    var p = p0;
    var amp = 0.5;
    var sum = 0.0;
    for (var k = 0; k < 4; k = k + 1) {
        sum = sum + amp * noise(p);
        p = mat2x2<f32>(1.6, 1.2, -1.2, 1.6) * p;
        amp = amp * 0.5;
    }
    return sum;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let ndc = vec2<f32>(in.pos.x / g.viewport.x * 2.0 - 1.0, 1.0 - in.pos.y / g.viewport.y * 2.0);
    let w = (g.inv_view_proj * vec4<f32>(ndc, 0.0, 1.0)).xy;
    let p = w * 0.07;
    let e = 0.6;
    let n = fbm(p);
    let nx = fbm(p + vec2<f32>(e * 0.1, 0.0));
    let ny = fbm(p + vec2<f32>(0.0, e * 0.1));
    // Bump lighting from the noise gradient, light from the top left.
    let normal = normalize(vec3<f32>((n - nx) * 14.0, (n - ny) * 14.0, 1.0));
    let light = clamp(dot(normal, normalize(vec3<f32>(-0.5, 0.6, 0.8))), 0.0, 1.0);
    // Strata and cracks.
    let strata = 0.5 + 0.5 * sin(w.y * 0.35 + n * 6.0);
    let crack = smoothstep(0.03, 0.0, abs(fbm(p * 1.7 + 7.0) - 0.5)) * smoothstep(0.35, 0.6, n);
    var rock = mix(vec3<f32>(0.40, 0.36, 0.32), vec3<f32>(0.60, 0.55, 0.48), n);
    rock = mix(rock, rock * vec3<f32>(0.92, 0.9, 0.95), strata * 0.5);
    rock = rock * (0.55 + 0.6 * light) * (1.0 - 0.3 * crack);
    // The waterfall wets a streak of rock.
    let wf = g.waterfall;
    let wet = smoothstep(wf.w * 1.2, wf.w * 0.3, abs(w.x - wf.x)) * step(w.y, wf.y);
    rock = mix(rock, rock * vec3<f32>(0.55, 0.62, 0.72), wet * 0.7);
    // Beyond the wall's bounds: darker, bluer.
    let outside = max(max(g.bounds_min.x - w.x, w.x - g.bounds_max.x), max(g.bounds_min.y - w.y, w.y - g.bounds_max.y));
    let edge = smoothstep(0.0, 2.0, outside);
    let beyond = vec3<f32>(0.10, 0.12, 0.15) * (0.7 + 0.6 * n);
    let color = mix(rock, beyond, edge);
    return vec4<f32>(to_linear(color), 1.0);
}
