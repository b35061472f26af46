// Particles: each instance's motion is a function of time, so the CPU uploads them only
// when emitters change. Kinds: 0 waterfall, 1 dust burst, 2 dust trickle, 3 leaf.
struct Inst {
    @location(0) origin: vec2<f32>,
    @location(1) t0: f32,
    @location(2) seed: f32,
    @location(3) kind: u32,
};

struct VsOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) color: vec4<f32>,
    @location(2) @interpolate(flat) kind: u32,
};

const TAU: f32 = 6.2831853;

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, inst: Inst) -> VsOut {
    let s = inst.seed;
    let h1 = hash1(s * 91.7 + 1.3);
    let h2 = hash1(s * 53.1 + 7.9);
    let h3 = hash1(s * 17.3 + 3.1);
    var p = inst.origin;
    var size = 0.6;
    var color = vec4<f32>(1.0);
    var angle = 0.0;
    var stretch = 1.0;
    switch inst.kind {
        case 0u: {
            let wf = g.waterfall;
            let life = 2.4;
            let ph = fract(g.time / life + inst.t0);
            let t = ph * life;
            let drop = wf.y - wf.z;
            let gravity = 2.0 * drop / (life * life);
            p = vec2<f32>(wf.x + (h1 - 0.5) * wf.w + (h2 - 0.5) * t * 2.0 + g.wind.x * t * 2.0,
                          wf.y - 0.5 * gravity * t * t);
            size = 0.25 + 0.35 * h3;
            stretch = 3.0;
            color = vec4<f32>(0.8, 0.9, 1.0, 0.22 * (1.0 - smoothstep(0.85, 1.0, ph)));
        }
        case 1u: {
            let life = 1.6;
            let age = g.time - inst.t0;
            if (age < 0.0 || age > life) {
                size = 0.0;
            }
            let dir = vec2<f32>(cos(h1 * TAU), abs(sin(h1 * TAU)) * 0.8 + 0.2);
            let v = dir * (3.0 + 9.0 * h2);
            p = inst.origin + v * age + vec2<f32>(0.0, -4.5 * age * age) + g.wind * age * 2.0;
            size = size * (1.2 + 1.5 * h3);
            color = vec4<f32>(0.74, 0.64, 0.5, 0.75 * (1.0 - age / life));
        }
        case 2u: {
            let life = 1.8;
            let ph = fract(g.time / life + s);
            p = inst.origin + vec2<f32>((h1 - 0.5) * 2.5, -0.8 - ph * 6.0) + g.wind * ph * 2.0;
            size = 0.3;
            color = vec4<f32>(0.85, 0.78, 0.66, 0.6 * (1.0 - ph));
        }
        default: {
            let life = 10.0;
            let ph = fract(g.time / life + h3);
            let t = ph * life;
            let drift = g.wind * (6.0 + 6.0 * h1) * t + vec2<f32>(0.0, -1.5 * t);
            let flutter = vec2<f32>(sin(g.time * 2.7 + s * 40.0) * 1.5, cos(g.time * 2.1 + s * 30.0));
            let span = g.bounds_max - g.bounds_min;
            let q = inst.origin + drift + flutter - g.bounds_min;
            p = g.bounds_min + q - floor(q / span) * span;
            size = 1.3;
            stretch = 1.8;
            angle = g.time * (1.0 + 2.0 * h2) + s * TAU;
            let c = mix(vec3<f32>(0.35, 0.62, 0.18), vec3<f32>(0.9, 0.52, 0.12), h2);
            color = vec4<f32>(c, sin(ph * 3.14159) * 0.95);
        }
    }
    let corner = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    )[vi];
    var local = corner * size;
    if (inst.kind == 0u) {
        local.y = local.y * stretch;
    } else if (inst.kind == 3u) {
        local.x = local.x * stretch;
        let cs = vec2<f32>(cos(angle), sin(angle));
        local = vec2<f32>(local.x * cs.x - local.y * cs.y, local.x * cs.y + local.y * cs.x);
    }
    var out: VsOut;
    out.pos = clip(p + local);
    out.uv = corner;
    out.color = color;
    out.kind = inst.kind;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let r = length(in.uv);
    var a = 1.0 - smoothstep(0.6, 1.0, r);
    if (in.kind == 3u) {
        a = 1.0 - smoothstep(0.85, 1.0, r);
    }
    let alpha = a * in.color.a;
    if (alpha <= 0.002) {
        discard;
    }
    return vec4<f32>(to_linear(in.color.rgb), alpha);
}
