// Kinect obstacle pass. Vertex positions are world metres; the view matrix maps world to the
// camera optical frame (x right, y down, z forward). Only obstacles are drawn: the ground and
// pits are cast analytically on the CPU and merged after readback (see `ground.rs`). The
// camera pass writes an Rg32Uint target: x = the f32 bits of the metric optical-axis depth,
// y = object id (low 16 bits) | round(65535·|cos θ|) << 16 (8 bytes a pixel to read back).
// The projector pass writes only the depth (R32Float).

struct View {
    world_to_cam: mat4x4<f32>,
    // fx, fy, cx, cy (pixels; pixel centres at integer coordinates)
    k: vec4<f32>,
    // width, height, near, far
    size: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;

struct VIn {
    @location(0) pos: vec3<f32>,
    @location(1) id: u32,
    @location(2) normal: vec3<f32>,
};

struct VOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) pc: vec3<f32>,
    @location(1) nc: vec3<f32>,
    @location(2) @interpolate(flat) id: u32,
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
    return o;
}

@fragment
fn fs_camera(f: VOut) -> @location(0) vec2<u32> {
    let ray = vec3<f32>(
        (f.clip.x - 0.5 - view.k.z) / view.k.x,
        (f.clip.y - 0.5 - view.k.w) / view.k.y,
        1.0,
    );
    let cos_inc = abs(dot(normalize(f.nc), ray)) / length(ray);
    let c = u32(round(clamp(cos_inc, 0.0, 1.0) * 65535.0));
    return vec2<u32>(bitcast<u32>(f.pc.z), (f.id & 0xffffu) | (c << 16u));
}

@fragment
fn fs_projector(f: VOut) -> @location(0) f32 {
    return f.pc.z;
}
