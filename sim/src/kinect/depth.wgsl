// Kinect depth pass. Vertex positions are world metres; the view matrix maps world to the
// camera optical frame (x right, y down, z forward). The camera pass writes an Rg32Uint
// target: x = the f32 bits of the metric optical-axis depth, y = object id (low 16 bits) |
// round(65535·|cos θ|) << 16 (8 bytes a pixel to read back). The projector pass writes only
// the depth (R32Float).

struct View {
    world_to_cam: mat4x4<f32>,
    // fx, fy, cx, cy (pixels; pixel centres at integer coordinates)
    k: vec4<f32>,
    // width, height, near, far
    size: vec4<f32>,
    // ground normal in the camera frame (xyz) and −(n·c) (w): ground z = w / dot(n, ray)
    ground: vec4<f32>,
    // x: number of pits
    counts: vec4<u32>,
};

struct Pit {
    // centre x, centre y, half x, half y
    c_h: vec4<f32>,
    // cos(yaw), sin(yaw)
    cs: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<storage, read> pits: array<Pit>;

struct VIn {
    @location(0) pos: vec3<f32>,
    @location(1) id: u32,
    @location(2) normal: vec3<f32>,
    @location(3) kind: u32,
};

struct VOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) pc: vec3<f32>,
    @location(1) nc: vec3<f32>,
    @location(2) @interpolate(flat) id: u32,
    @location(3) @interpolate(flat) kind: u32,
    @location(4) world_xy: vec2<f32>,
};

@vertex
fn vs_main(v: VIn) -> VOut {
    var o: VOut;
    let pc = (view.world_to_cam * vec4<f32>(v.pos, 1.0)).xyz;
    let w = view.size.x;
    let h = view.size.y;
    let near = view.size.z;
    let far = view.size.w;
    o.clip = vec4<f32>(
        (2.0 * view.k.x / w) * pc.x + (2.0 * (view.k.z + 0.5) / w - 1.0) * pc.z,
        -(2.0 * view.k.y / h) * pc.y + (1.0 - 2.0 * (view.k.w + 0.5) / h) * pc.z,
        far * (pc.z - near) / (far - near),
        pc.z,
    );
    o.pc = pc;
    o.nc = (view.world_to_cam * vec4<f32>(v.normal, 0.0)).xyz;
    o.id = v.id;
    o.kind = v.kind;
    o.world_xy = v.pos.xy;
    return o;
}

fn in_pit(p: vec2<f32>) -> bool {
    for (var i = 0u; i < view.counts.x; i = i + 1u) {
        let pit = pits[i];
        let d = p - pit.c_h.xy;
        let lx = pit.cs.x * d.x + pit.cs.y * d.y;
        let ly = -pit.cs.y * d.x + pit.cs.x * d.y;
        if (abs(lx) <= pit.c_h.z && abs(ly) <= pit.c_h.w) {
            return true;
        }
    }
    return false;
}

struct Surface {
    z: f32,
    cos_inc: f32,
};

fn surface(f: VOut) -> Surface {
    let ray = vec3<f32>(
        (f.clip.x - 0.5 - view.k.z) / view.k.x,
        (f.clip.y - 0.5 - view.k.w) / view.k.y,
        1.0,
    );
    var s: Surface;
    var n = f.nc;
    s.z = f.pc.z;
    if (f.kind == 1u) {
        if (in_pit(f.world_xy)) {
            discard;
        }
        n = view.ground.xyz;
        s.z = view.ground.w / dot(n, ray);
        if (s.z <= 0.0 || s.z > view.size.w) {
            discard;
        }
    }
    s.cos_inc = abs(dot(normalize(n), ray)) / length(ray);
    return s;
}

@fragment
fn fs_camera(f: VOut) -> @location(0) vec2<u32> {
    let s = surface(f);
    let c = u32(round(clamp(s.cos_inc, 0.0, 1.0) * 65535.0));
    return vec2<u32>(bitcast<u32>(s.z), (f.id & 0xffffu) | (c << 16u));
}

@fragment
fn fs_projector(f: VOut) -> @location(0) f32 {
    return surface(f).z;
}
