//! The 3D view on the GPU: wgpu renders the mesh and the line overlays into the viewer's own
//! color and depth textures; the resolved color texture is registered with egui-wgpu's renderer
//! as a native texture and shown as an egui image (so it renders in egui_kittest too).
//!
//! The mesh is uploaded once: positions, normals and faces as storage buffers that the vertex
//! shader reads by `vertex_index` (3 per face). After a cut only the per-face label buffer, the
//! palette (colors, visibility) and the per-vertex field change.
//!
//! A frame is two passes: the mesh into a kept image and depth, only when what the mesh shows
//! changed (`MeshKey`); then that image and the overlay lines (strokes, marks, isolines,
//! outlines) over it, tested against the kept depth. Drawing a stroke redraws only the overlay.

use crate::palette;
use crate::state::{Side, ViewerState};
use eframe::egui;
use eframe::egui_wgpu::{self, wgpu};
use glam::Mat4;
use std::sync::Arc;
use wgpu::util::DeviceExt;

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Vertices per draw call of the mesh (and of the overlay lines) on a CPU adapter (Mesa's lavapipe
/// or llvmpipe): whole faces (a multiple of 3; the lines' 6 vertices per segment too) in whole
/// vectors of llvmpipe's vertex shader (a multiple of 8), below its draw module's segment of 4,095
/// vertices.
///
/// Mesa's draw module shades a draw in segments of at most 4,095 vertices, 8 at a time. A segment
/// whose count is not a multiple of 8 ends in lanes that are not vertices, and its clip test
/// counts them as clipped (Mesa's `draw_llvm.c` says so: "might run the pipeline for nothing").
/// Every segment of one long draw then goes through the clipping pipeline, whose vertex buffer
/// resets the ids of all 4,095 vertices at each of its flushes. At 885k vertices this took about
/// half of lavapipe's time, and a frame 1-4 s. In runs of 4,080 vertices none of the mesh's
/// segments goes there (docs/VIEWER_LATENCY.md, "The mesh drawn in runs on a CPU adapter").
pub const CPU_DRAW_RUN: u32 = 4080;
const _: () = assert!(CPU_DRAW_RUN.is_multiple_of(24) && CPU_DRAW_RUN < 4095);

/// The vertex ranges of a draw of `total` vertices: runs of `run` vertices (the last one shorter),
/// or one range for all of them when `run` is `None`.
pub fn draw_runs(total: u32, run: Option<u32>) -> impl Iterator<Item = std::ops::Range<u32>> {
    let step = run.unwrap_or(total).max(1);
    (0..total.div_ceil(step)).map(move |i| i * step..((i + 1) * step).min(total))
}

const SHADER: &str = r#"
struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,
    // width, height (physical pixels), line depth bias (world units), unused
    viewport: vec4<f32>,
    // wireframe, show field, palette length, unused
    flags: vec4<u32>,
};
@group(0) @binding(0) var<uniform> g: Globals;
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> normals: array<f32>;
@group(0) @binding(3) var<storage, read> faces: array<u32>;
@group(0) @binding(4) var<storage, read> labels: array<u32>;
@group(0) @binding(5) var<storage, read> field: array<f32>;
@group(0) @binding(6) var<storage, read> palette: array<vec4<f32>>;

struct MeshOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) world: vec3<f32>,
    @location(2) color: vec3<f32>,
    @location(3) bary: vec3<f32>,
    @location(4) field: f32,
};

@vertex
fn vs_mesh(@builtin(vertex_index) vi: u32) -> MeshOut {
    let f = vi / 3u;
    let c = vi % 3u;
    let v = faces[3u * f + c];
    let p = vec3<f32>(positions[3u * v], positions[3u * v + 1u], positions[3u * v + 2u]);
    let n = vec3<f32>(normals[3u * v], normals[3u * v + 1u], normals[3u * v + 2u]);
    let l = min(labels[f], g.flags.z - 1u);
    let col = palette[l];
    var o: MeshOut;
    if (col.a < 0.5) {
        o.pos = vec4<f32>(0.0, 0.0, -2.0, 1.0);
    } else {
        o.pos = g.view_proj * vec4<f32>(p, 1.0);
    }
    o.normal = n;
    o.world = p;
    o.color = col.rgb;
    o.bary = vec3<f32>(select(0.0, 1.0, c == 0u), select(0.0, 1.0, c == 1u), select(0.0, 1.0, c == 2u));
    o.field = field[v];
    return o;
}

// Viridis-like colormap (linear RGB) of t in [0, 1].
fn colormap(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0);
    let c0 = vec3<f32>(0.0753, 0.0006, 0.0861);
    let c1 = vec3<f32>(0.0410, 0.1733, 0.3806);
    let c2 = vec3<f32>(0.0194, 0.3953, 0.2470);
    let c3 = vec3<f32>(0.3553, 0.6187, 0.0463);
    let c4 = vec3<f32>(0.9420, 0.8228, 0.0128);
    let s = x * 4.0;
    if (s < 1.0) { return mix(c0, c1, s); }
    if (s < 2.0) { return mix(c1, c2, s - 1.0); }
    if (s < 3.0) { return mix(c2, c3, s - 2.0); }
    return mix(c3, c4, s - 3.0);
}

@fragment
fn fs_mesh(i: MeshOut, @builtin(front_facing) ff: bool) -> @location(0) vec4<f32> {
    var n = normalize(i.normal);
    if (!ff) { n = -n; }
    let vdir = normalize(g.eye.xyz - i.world);
    let l = normalize(g.light.xyz);
    let diff = max(dot(n, l), 0.0);
    let h = normalize(l + vdir);
    let spec = pow(max(dot(n, h), 0.0), 48.0) * 0.12;
    var base = i.color;
    if (g.flags.y == 1u) {
        base = colormap(i.field);
    }
    var rgb = base * (0.25 + 0.75 * diff) + vec3<f32>(spec);
    if (g.flags.x == 1u) {
        let d = fwidth(i.bary);
        let a = smoothstep(vec3<f32>(0.0), d * 1.2, i.bary);
        let e = min(min(a.x, a.y), a.z);
        rgb = mix(rgb * 0.3, rgb, e);
    }
    return vec4<f32>(rgb, 1.0);
}

struct LineOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) color: vec4<f32>,
};

// The overlay's segments, 11 floats each (`LineSeg`: a, b, color, width), each drawn as two
// triangles (6 vertices) by plain draws rather than one instance per segment: on a CPU adapter
// every instance would be a draw of its own.
@group(0) @binding(7) var<storage, read> segs: array<f32>;

@vertex
fn vs_line(@builtin(vertex_index) index: u32) -> LineOut {
    let k = 11u * (index / 6u);
    let vi = index % 6u;
    let a = vec3<f32>(segs[k], segs[k + 1u], segs[k + 2u]);
    let b = vec3<f32>(segs[k + 3u], segs[k + 4u], segs[k + 5u]);
    let color = vec4<f32>(segs[k + 6u], segs[k + 7u], segs[k + 8u], segs[k + 9u]);
    let width = segs[k + 10u];
    var ts = array<f32, 6>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0);
    var ss = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let t = ts[vi];
    let s = ss[vi];
    let bias = g.viewport.z;
    let pa = a + normalize(g.eye.xyz - a) * bias;
    let pb = b + normalize(g.eye.xyz - b) * bias;
    let ca = g.view_proj * vec4<f32>(pa, 1.0);
    let cb = g.view_proj * vec4<f32>(pb, 1.0);
    let half = g.viewport.xy * 0.5;
    let sa = ca.xy / ca.w * half;
    let sb = cb.xy / cb.w * half;
    var dir = sb - sa;
    if (length(dir) < 1e-6) { dir = vec2<f32>(1.0, 0.0); }
    dir = normalize(dir);
    let nrm = vec2<f32>(-dir.y, dir.x);
    var c = ca;
    if (t > 0.5) { c = cb; }
    let off = (nrm * s + dir * (2.0 * t - 1.0)) * width * 0.5 / half;
    var o: LineOut;
    o.pos = vec4<f32>(c.xy + off * c.w, c.z, c.w);
    o.color = color;
    return o;
}

@fragment
fn fs_line(i: LineOut) -> @location(0) vec4<f32> {
    return i.color;
}

// The mesh's last image, under the overlay: one triangle over the whole target.
@group(0) @binding(8) var mesh_image: texture_2d<f32>;

@vertex
fn vs_blit(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32((i << 1u) & 2u);
    let y = f32(i & 2u);
    return vec4<f32>(2.0 * x - 1.0, 1.0 - 2.0 * y, 0.0, 1.0);
}

@fragment
fn fs_blit(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(mesh_image, vec2<i32>(p.xy), 0);
}
"#;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    viewport: [f32; 4],
    flags: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LineSeg {
    a: [f32; 3],
    b: [f32; 3],
    color: [f32; 4],
    width: f32,
}

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

struct MeshBuffers {
    bind_group: wgpu::BindGroup,
    labels: wgpu::Buffer,
    field: wgpu::Buffer,
    palette: wgpu::Buffer,
    palette_len: u32,
    n_faces: u32,
    n_vertices: usize,
}

struct Targets {
    size: [u32; 2],
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    /// The mesh alone, resolved: what the overlay is drawn on when only the overlay changed.
    mesh_image: wgpu::TextureView,
    blit_group: wgpu::BindGroup,
}

/// View options the panel toggles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewOptions {
    pub wireframe: bool,
    pub show_field: bool,
    pub show_candidates: bool,
    pub background: [f32; 3],
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions { wireframe: false, show_field: false, show_candidates: true, background: [0.11, 0.12, 0.14] }
    }
}

/// What the last frame was rendered from; equal keys mean the texture is already right.
#[derive(Debug, Clone, PartialEq)]
struct FrameKey {
    gen: crate::state::Generations,
    size: [u32; 2],
    view_proj: [f32; 16],
    opts: (bool, bool, bool),
    ppp: u32,
}

/// What the mesh's own image depends on: the overlay lines (strokes, marks, candidates) are
/// drawn over a kept image of it, so a stroke being drawn does not draw the mesh again.
#[derive(Clone, Copy, PartialEq)]
struct MeshKey {
    /// [`GpuView::written`] when the image was drawn.
    written: u64,
    size: [u32; 2],
    view_proj: [f32; 16],
    wireframe: bool,
    show_field: bool,
    background: [u32; 3],
}

/// The GPU side of the 3D view.
pub struct GpuView {
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: std::sync::Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    layout: wgpu::BindGroupLayout,
    line_layout: wgpu::BindGroupLayout,
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    blit_pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    mesh: Option<MeshBuffers>,
    /// The overlay's segments (their bind group, which holds their buffer) and how many.
    lines: Option<(wgpu::BindGroup, u32)>,
    targets: Option<Targets>,
    samples: u32,
    /// Vertices per draw call of the mesh and of the lines (`Some(CPU_DRAW_RUN)` on a CPU
    /// adapter, else one draw each).
    draw_run: Option<u32>,
    texture_id: Option<egui::TextureId>,
    seen: crate::state::Generations,
    /// The labels and field last written to the mesh's buffers (kept, so that showing the same
    /// ones again writes nothing).
    uploaded: (Option<Arc<Vec<u32>>>, Option<Arc<Vec<f32>>>),
    /// The palette last written (an accept or an undo often asks for the same one again).
    palette_written: Vec<[f32; 4]>,
    /// Counts the writes that change what the mesh shows (a mesh, labels, palette, field): the
    /// kept mesh image is drawn again only after one, so an accept or an undo that shows what
    /// the GPU holds draws only the overlay.
    written: u64,
    last: Option<FrameKey>,
    /// The mesh image kept in the targets (`None`: none yet, or the targets are new).
    last_mesh: Option<MeshKey>,
    /// Adapter description, for the status bar and tests.
    pub adapter_info: String,
    /// Frames actually rendered (not skipped as unchanged).
    pub frames_rendered: u64,
    /// Of them, the frames that drew the mesh (the others drew only the overlay over its kept
    /// image: tests check that drawing a stroke does not draw the mesh).
    pub mesh_renders: u64,
    /// How many times the labels and the field were written to the GPU (tests: an accept or an
    /// undo of a shown proposal writes neither).
    pub uploads: [u64; 2],
    /// The last frame's time in each step of `render`: labels, field, lines (built and
    /// uploaded), and the draw's encoding and submission (`HARMSEG_VIEWER_FRAME_LOG` prints them).
    pub timing: [std::time::Duration; 4],
    /// Why the mesh could not be uploaded, if it could not.
    pub upload_error: Option<String>,
}

impl GpuView {
    /// Creates the pipelines; fails (with a message) on a device without storage buffers in
    /// vertex shaders (e.g. the GL backend's downlevel limits).
    pub fn new(rs: &egui_wgpu::RenderState) -> Result<GpuView, String> {
        let device = rs.device.clone();
        let info = rs.adapter.get_info();
        let adapter_info = format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type);
        let limits = device.limits();
        if limits.max_storage_buffers_per_shader_stage < 6 {
            return Err(format!(
                "the GPU device ({adapter_info}) allows {} storage buffers per shader stage; the 3D view needs 6 \
                 (use a Vulkan, Metal or DX12 driver, e.g. Mesa's lavapipe: mesa-vulkan-drivers)",
                limits.max_storage_buffers_per_shader_stage
            ));
        }
        let f_color = rs.adapter.get_texture_format_features(COLOR_FORMAT);
        let f_depth = rs.adapter.get_texture_format_features(DEPTH_FORMAT);
        let samples =
            if f_color.flags.sample_count_supported(4) && f_depth.flags.sample_count_supported(4) { 4 } else { 1 };
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("harmseg view shader"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let storage = |binding: u32| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let uniform = wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        // A bind group layout and the pipeline layout of it alone.
        let layouts = |label: &str, entries: &[wgpu::BindGroupLayoutEntry]| {
            let group = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries });
            let pipeline = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(label),
                bind_group_layouts: &[Some(&group)],
                immediate_size: 0,
            });
            (group, pipeline)
        };
        let ms = wgpu::MultisampleState { count: samples, mask: !0, alpha_to_coverage_enabled: false };
        // A pipeline of triangles from `vs` and `fs` (no vertex buffers: each shader reads its
        // storage) into the view's color target, with `depth_compare` and `depth_write`.
        let pipeline = |label: &str,
                        layout: &wgpu::PipelineLayout,
                        (vs, fs): (&str, &str),
                        (depth_compare, depth_write): (wgpu::CompareFunction, bool),
                        blend: Option<wgpu::BlendState>| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(depth_compare),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: ms,
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        use wgpu::CompareFunction::{Always, LessEqual};
        let (layout, pl) = layouts(
            "harmseg view layout",
            &[uniform, storage(1), storage(2), storage(3), storage(4), storage(5), storage(6)],
        );
        let mesh_pipeline = pipeline("harmseg mesh", &pl, ("vs_mesh", "fs_mesh"), (LessEqual, true), None);
        // The lines read the globals and their own segments (binding 7), in a layout of their own.
        let (line_layout, line_pl) = layouts("harmseg lines layout", &[uniform, storage(7)]);
        let line_pipeline = pipeline(
            "harmseg lines",
            &line_pl,
            ("vs_line", "fs_line"),
            (LessEqual, false),
            Some(wgpu::BlendState::ALPHA_BLENDING),
        );
        let (blit_layout, blit_pl) = layouts(
            "harmseg blit layout",
            &[wgpu::BindGroupLayoutEntry {
                binding: 8,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        );
        // Writes the kept mesh image into every sample of the target and leaves the kept depth
        // as it is, for the lines to be tested against.
        let blit_pipeline = pipeline("harmseg blit", &blit_pl, ("vs_blit", "fs_blit"), (Always, false), None);
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("harmseg globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(GpuView {
            device,
            queue: rs.queue.clone(),
            renderer: rs.renderer.clone(),
            layout,
            line_layout,
            mesh_pipeline,
            line_pipeline,
            blit_layout,
            blit_pipeline,
            globals,
            mesh: None,
            lines: None,
            targets: None,
            samples,
            draw_run: (info.device_type == wgpu::DeviceType::Cpu).then_some(CPU_DRAW_RUN),
            texture_id: None,
            seen: crate::state::Generations { mesh: u64::MAX, ..Default::default() },
            uploaded: (None, None),
            palette_written: Vec::new(),
            written: 0,
            uploads: [0; 2],
            last: None,
            last_mesh: None,
            adapter_info,
            frames_rendered: 0,
            mesh_renders: 0,
            timing: Default::default(),
            upload_error: None,
        })
    }

    fn storage_init(&self, label: &str, bytes: &[u8]) -> wgpu::Buffer {
        let pad;
        let contents = if bytes.is_empty() {
            pad = [0u8; 16];
            &pad[..]
        } else {
            bytes
        };
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        })
    }

    /// Uploads the mesh (once per mesh).
    fn upload_mesh(&mut self, state: &ViewerState) {
        let Some(d) = &state.data else {
            self.mesh = None;
            return;
        };
        let m = &d.mesh;
        // The largest storage buffer is the faces' (3 u32 per face): refuse what the device cannot
        // bind rather than fail validation (which would abort).
        let limits = self.device.limits();
        let need = (m.n_faces() as u64 * 12).max(m.n_vertices() as u64 * 12);
        let max = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        if need > max {
            self.mesh = None;
            self.upload_error = Some(format!(
                "the mesh is too large for this GPU's buffers ({} MB needed, {} MB allowed): it cannot be drawn",
                need >> 20,
                max >> 20
            ));
            return;
        }
        self.upload_error = None;
        let pos: Vec<f32> = m.vertices().iter().flat_map(|p| p.map(|c| c as f32)).collect();
        let nrm: Vec<f32> = d.normals.iter().flat_map(|n| *n).collect();
        let faces: Vec<u32> = m.faces().iter().flat_map(|t| t.map(|v| v as u32)).collect();
        let labels = vec![0u32; m.n_faces()];
        let field = vec![0f32; m.n_vertices()];
        let palette_len = 256u32;
        let palette = vec![[1f32; 4]; palette_len as usize];
        let bp = self.storage_init("positions", bytemuck::cast_slice(&pos));
        let bn = self.storage_init("normals", bytemuck::cast_slice(&nrm));
        let bf = self.storage_init("faces", bytemuck::cast_slice(&faces));
        let bl = self.storage_init("labels", bytemuck::cast_slice(&labels));
        let bu = self.storage_init("field", bytemuck::cast_slice(&field));
        let bc = self.storage_init("palette", bytemuck::cast_slice(&palette));
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("harmseg mesh bind group"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.globals.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: bp.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: bn.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: bf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: bl.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 5, resource: bu.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 6, resource: bc.as_entire_binding() },
            ],
        });
        self.mesh = Some(MeshBuffers {
            bind_group,
            labels: bl,
            field: bu,
            palette: bc,
            palette_len,
            n_faces: m.n_faces() as u32,
            n_vertices: m.n_vertices(),
        });
        // Everything that lives in the new buffers must be written again.
        self.seen.labels = u64::MAX;
        self.seen.palette = u64::MAX;
        self.seen.field = u64::MAX;
        self.uploaded = (None, None);
        self.palette_written.clear();
    }

    /// Re-uploads what changed since the last frame.
    fn sync(&mut self, state: &ViewerState, opts: &ViewOptions, ppp: f32) {
        if self.seen.mesh != state.gen.mesh {
            self.upload_mesh(state);
            self.seen.mesh = state.gen.mesh;
            self.written += 1;
        }
        let Some(mb) = &self.mesh else { return };
        let t0 = std::time::Instant::now();
        self.timing = Default::default();
        if self.seen.labels != state.gen.labels {
            // The proposal's or the accepted labels, ready from the worker; not again when the
            // buffer holds them already (an accept shows the proposal's labels, and the document
            // that follows shares them).
            let l = match state.proposal() {
                Some(p) => &p.gpu_labels,
                None => state.gpu_labels(),
            };
            let same = self.uploaded.0.as_ref().is_some_and(|u| Arc::ptr_eq(u, l));
            if !same && l.len() == mb.n_faces as usize && !l.is_empty() {
                self.queue.write_buffer(&mb.labels, 0, bytemuck::cast_slice(l));
                self.uploaded.0 = Some(l.clone());
                self.uploads[0] += 1;
                self.written += 1;
            }
            self.seen.labels = state.gen.labels;
        }
        if self.seen.palette != state.gen.palette {
            let mut pal = vec![[0f32; 4]; mb.palette_len as usize];
            for (i, c) in pal.iter_mut().enumerate() {
                let rgb = state.part_color(i).map(srgb_to_linear);
                let vis = state.part_visible(i) || state.proposal().is_some_and(|p| p.new_label == i);
                *c = [rgb[0], rgb[1], rgb[2], if vis { 1.0 } else { 0.0 }];
            }
            if pal != self.palette_written {
                self.queue.write_buffer(&mb.palette, 0, bytemuck::cast_slice(&pal));
                self.palette_written = pal;
                self.written += 1;
            }
            self.seen.palette = state.gen.palette;
        }
        self.timing[0] = t0.elapsed();
        let t0 = std::time::Instant::now();
        if self.seen.field != state.gen.field {
            // The shader reads the field only while a proposal is shown (`show_field`), so
            // without one nothing is written; with one, its field unless the buffer holds it.
            if let Some(p) = state.proposal() {
                let f = &p.gpu_field;
                let same = self.uploaded.1.as_ref().is_some_and(|u| Arc::ptr_eq(u, f));
                if !same && f.len() == mb.n_vertices && !f.is_empty() {
                    self.queue.write_buffer(&mb.field, 0, bytemuck::cast_slice(f));
                    self.uploaded.1 = Some(f.clone());
                    self.uploads[1] += 1;
                    self.written += 1;
                } else if !same && mb.n_vertices > 0 {
                    self.queue.write_buffer(&mb.field, 0, bytemuck::cast_slice(&vec![0f32; mb.n_vertices]));
                    self.uploaded.1 = None;
                    self.uploads[1] += 1;
                    self.written += 1;
                }
            }
            self.seen.field = state.gen.field;
        }
        self.timing[1] = t0.elapsed();
        let t0 = std::time::Instant::now();
        let line_key = state.gen.lines ^ ((opts.show_candidates as u64) << 63) ^ ((ppp.to_bits() as u64) << 20);
        if self.seen.lines != line_key {
            let segs = line_segments(state, opts, ppp);
            // At most what the device's storage binding and one draw's vertex count can hold.
            let limits = self.device.limits();
            let max = (limits.max_storage_buffer_binding_size.min(limits.max_buffer_size)
                / std::mem::size_of::<LineSeg>() as u64)
                .min(u64::from(u32::MAX / 6)) as usize;
            let segs = &segs[..segs.len().min(max)];
            self.lines = if segs.is_empty() {
                None
            } else {
                let buf = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("harmseg lines"),
                    contents: bytemuck::cast_slice(segs),
                    usage: wgpu::BufferUsages::STORAGE,
                });
                let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("harmseg lines bind group"),
                    layout: &self.line_layout,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: self.globals.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 7, resource: buf.as_entire_binding() },
                    ],
                });
                Some((bind_group, segs.len() as u32))
            };
            self.seen.lines = line_key;
        }
        self.timing[2] = t0.elapsed();
    }

    fn ensure_targets(&mut self, size: [u32; 2]) {
        if self.targets.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 };
        // egui samples textures as gamma-encoded values: the resolved color texture is rendered
        // through an sRGB view (linear blending, encoding on store) and shown through a plain
        // Rgba8Unorm view of the same bytes.
        let tex = |label: &str, format, samples, usage, view_formats: &[wgpu::TextureFormat]| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats,
            })
        };
        let resolve = tex(
            "harmseg view color",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            &[wgpu::TextureFormat::Rgba8Unorm],
        );
        let msaa = (self.samples > 1).then(|| {
            tex("harmseg view msaa", COLOR_FORMAT, self.samples, wgpu::TextureUsages::RENDER_ATTACHMENT, &[])
                .create_view(&Default::default())
        });
        let depth = tex("harmseg view depth", DEPTH_FORMAT, self.samples, wgpu::TextureUsages::RENDER_ATTACHMENT, &[])
            .create_view(&Default::default());
        let resolve_view = resolve.create_view(&Default::default());
        let mesh_image = tex(
            "harmseg view mesh image",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            &[],
        )
        .create_view(&Default::default());
        let blit_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("harmseg blit bind group"),
            layout: &self.blit_layout,
            entries: &[wgpu::BindGroupEntry { binding: 8, resource: wgpu::BindingResource::TextureView(&mesh_image) }],
        });
        let egui_view = resolve.create_view(&wgpu::TextureViewDescriptor {
            format: Some(wgpu::TextureFormat::Rgba8Unorm),
            ..Default::default()
        });
        {
            let mut r = self.renderer.write();
            match self.texture_id {
                None => {
                    self.texture_id =
                        Some(r.register_native_texture(&self.device, &egui_view, wgpu::FilterMode::Linear))
                }
                Some(id) => {
                    r.update_egui_texture_from_wgpu_texture(&self.device, &egui_view, wgpu::FilterMode::Linear, id)
                }
            }
        }
        self.targets = Some(Targets { size, msaa, depth, resolve, resolve_view, mesh_image, blit_group });
        self.last = None;
        self.last_mesh = None;
    }

    /// Renders the view for a `size` (physical pixels) target if anything changed; returns the
    /// egui texture to show.
    pub fn render(
        &mut self,
        state: &ViewerState,
        opts: &ViewOptions,
        size: [u32; 2],
        ppp: f32,
    ) -> Option<egui::TextureId> {
        let size = [size[0].clamp(1, 8192), size[1].clamp(1, 8192)];
        self.sync(state, opts, ppp);
        self.ensure_targets(size);
        let aspect = size[0] as f32 / size[1] as f32;
        let cam = &state.camera;
        let vp: Mat4 = cam.view_proj(aspect);
        let key = FrameKey {
            gen: state.gen,
            size,
            view_proj: vp.to_cols_array(),
            opts: (opts.wireframe, opts.show_field, opts.show_candidates),
            ppp: ppp.to_bits(),
        };
        if self.last.as_ref() == Some(&key) {
            return self.texture_id;
        }
        let (right, up) = cam.right_up();
        let light = (-cam.forward() + 0.45 * up - 0.35 * right).normalize();
        let show_field = opts.show_field && state.proposal().is_some();
        let g = Globals {
            view_proj: vp.to_cols_array_2d(),
            eye: cam.eye().extend(1.0).to_array(),
            light: light.extend(0.0).to_array(),
            viewport: [size[0] as f32, size[1] as f32, 0.004 * cam.scene_radius, 0.0],
            flags: [opts.wireframe as u32, show_field as u32, self.mesh.as_ref().map_or(1, |m| m.palette_len), 0],
        };
        let t_draw = std::time::Instant::now();
        self.queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&g));
        let t = self.targets.as_ref()?;
        let mut enc =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("harmseg view") });
        let mesh_key = MeshKey {
            written: self.written,
            size,
            view_proj: vp.to_cols_array(),
            wireframe: opts.wireframe,
            show_field,
            background: opts.background.map(f32::to_bits),
        };
        let attachment = |view, resolve_target, load| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
            })
        };
        let depth = |load| wgpu::RenderPassDepthStencilAttachment {
            view: &t.depth,
            depth_ops: Some(wgpu::Operations { load, store: wgpu::StoreOp::Store }),
            stencil_ops: None,
        };
        // The mesh, when what it shows changed: into the kept image and depth.
        if self.last_mesh != Some(mesh_key) {
            let bg = opts.background.map(|c| srgb_to_linear(c) as f64);
            let clear = wgpu::LoadOp::Clear(wgpu::Color { r: bg[0], g: bg[1], b: bg[2], a: 1.0 });
            let (view, resolve_target) = match &t.msaa {
                Some(m) => (m, Some(&t.mesh_image)),
                None => (&t.mesh_image, None),
            };
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("harmseg mesh pass"),
                color_attachments: &[attachment(view, resolve_target, clear)],
                depth_stencil_attachment: Some(depth(wgpu::LoadOp::Clear(1.0))),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.mesh_renders += 1;
            if let Some(mb) = &self.mesh {
                pass.set_pipeline(&self.mesh_pipeline);
                pass.set_bind_group(0, &mb.bind_group, &[]);
                for run in draw_runs(3 * mb.n_faces, self.draw_run) {
                    pass.draw(run, 0..1);
                }
            }
        }
        // The kept mesh image, then the lines over it (tested against the kept depth).
        {
            let (view, resolve_target) = match &t.msaa {
                Some(m) => (m, Some(&t.resolve_view)),
                None => (&t.resolve_view, None),
            };
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("harmseg overlay pass"),
                color_attachments: &[attachment(view, resolve_target, wgpu::LoadOp::Clear(wgpu::Color::BLACK))],
                depth_stencil_attachment: Some(depth(wgpu::LoadOp::Load)),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.blit_pipeline);
            pass.set_bind_group(0, &t.blit_group, &[]);
            pass.draw(0..3, 0..1);
            if let (Some(_), Some((bind_group, n))) = (&self.mesh, &self.lines) {
                pass.set_pipeline(&self.line_pipeline);
                pass.set_bind_group(0, bind_group, &[]);
                for run in draw_runs(6 * n, self.draw_run) {
                    pass.draw(run, 0..1);
                }
            }
        }
        self.queue.submit([enc.finish()]);
        self.timing[3] = t_draw.elapsed();
        self.last = Some(key);
        self.last_mesh = Some(mesh_key);
        self.frames_rendered += 1;
        self.texture_id
    }

    /// Reads the current view texture back (RGBA8, sRGB), for tests and the view-only export.
    pub fn read_back(&self) -> Option<image::RgbaImage> {
        let t = self.targets.as_ref()?;
        let (w, h) = (t.size[0], t.size[1]);
        let row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buf = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("harmseg readback"),
            size: (row * h) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &t.resolve,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(h) },
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        self.queue.submit([enc.finish()]);
        let slice = buf.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(std::time::Duration::from_secs(30)) })
            .ok()?;
        rx.recv().ok()?.ok()?;
        let data = slice.get_mapped_range().ok()?;
        let mut img = image::RgbaImage::new(w, h);
        for y in 0..h {
            let src = &data[(y * row) as usize..(y * row + w * 4) as usize];
            img.as_mut()[(y * w * 4) as usize..((y + 1) * w * 4) as usize].copy_from_slice(src);
        }
        drop(data);
        buf.unmap();
        Some(img)
    }
}

/// The overlay lines: the accepted cuts' outline, candidate isolines (thin), the cut (thick),
/// the strokes, the side marks.
fn line_segments(state: &ViewerState, opts: &ViewOptions, ppp: f32) -> Vec<LineSeg> {
    let mut out = Vec::new();
    let lin = |c: [f32; 4]| [srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2]), c[3]];
    // The accepted cuts' outline, under the proposal's lines.
    let outline = lin(palette::OUTLINE);
    for s in state.accepted_outline().iter() {
        out.push(LineSeg { a: s[0], b: s[1], color: outline, width: 2.0 * ppp });
    }
    if let Some(p) = state.proposal() {
        for (k, segs) in p.candidate_segments.iter().enumerate() {
            let (color, width) = if k == p.row {
                (lin(palette::CHOSEN), 3.5 * ppp)
            } else if opts.show_candidates {
                (lin(palette::CANDIDATE), 1.2 * ppp)
            } else {
                continue;
            };
            for s in segs {
                out.push(LineSeg { a: s[0], b: s[1], color, width });
            }
        }
    }
    let stroke_color = lin(palette::STROKE);
    for s in state.pending_strokes().iter().chain(state.drawing.iter()) {
        for w in s.points.windows(2) {
            out.push(LineSeg { a: w[0], b: w[1], color: stroke_color, width: 3.0 * ppp });
        }
        if s.points.len() == 1 {
            out.push(LineSeg { a: s.points[0], b: s.points[0], color: stroke_color, width: 5.0 * ppp });
        }
    }
    // The side marks of the proposed cut and the one being painted, over everything else.
    if let Some(m) = state.mesh() {
        let marks = state.pending_marks();
        let painting = state.painting.as_ref().map(|(side, vs)| (*side, vs));
        let all = marks
            .inside
            .iter()
            .map(|mk| (Side::Inside, mk))
            .chain(marks.outside.iter().map(|mk| (Side::Outside, mk)))
            .chain(painting);
        for (side, mark) in all {
            let color = lin(if side == Side::Inside { palette::INSIDE_MARK } else { palette::OUTSIDE_MARK });
            mark_segments(&mut out, m, mark, color, lin(palette::MARK_RIM), ppp);
        }
    }
    out
}

/// One side mark: a dot at each of its vertices, joined along the mesh edges of a painted path,
/// in `color` over a dark rim (ids out of the mesh are skipped: the library refuses them).
fn mark_segments(out: &mut Vec<LineSeg>, m: &harmseg::Mesh, mark: &[usize], color: [f32; 4], rim: [f32; 4], ppp: f32) {
    let n = m.n_vertices();
    let mark: Vec<usize> = mark.iter().copied().filter(|&v| v < n).collect();
    let p = |v: usize| m.vertices()[v].map(|c| c as f32);
    for (c, path, dot) in [(rim, 6.0, 11.0), (color, 3.0, 7.0)] {
        for w in mark.windows(2) {
            if m.neighbours(w[0]).contains(&w[1]) {
                out.push(LineSeg { a: p(w[0]), b: p(w[1]), color: c, width: path * ppp });
            }
        }
        for &v in &mark {
            out.push(LineSeg { a: p(v), b: p(v), color: c, width: dot * ppp });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cpu_draw_runs_cover_every_face_once_in_whole_vectors() {
        for total in [0, 3, 4077, 4080, 4083, 3 * 1_769_472] {
            let runs: Vec<_> = draw_runs(total, Some(CPU_DRAW_RUN)).collect();
            let mut next = 0;
            for (i, r) in runs.iter().enumerate() {
                assert_eq!(r.start, next);
                assert!(r.end > r.start);
                if i + 1 < runs.len() {
                    assert_eq!(r.len() as u32, CPU_DRAW_RUN);
                }
                next = r.end;
            }
            assert_eq!(next, total);
            let one: Vec<_> = draw_runs(total, None).map(|r| (r.start, r.end)).collect();
            assert_eq!(one, if total == 0 { vec![] } else { vec![(0, total)] });
        }
    }
}
