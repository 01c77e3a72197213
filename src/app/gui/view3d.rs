//! The 3D view: a wgpu paint callback inside egui. Pipelines and buffers live in egui_wgpu's
//! `callback_resources` (created once at start-up); each frame's callback carries the camera
//! and, when the scene changed, the new scene to upload in `prepare`.

use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu::{self, CallbackResources, CallbackTrait, ScreenDescriptor};
use eframe::wgpu;
use eframe::wgpu::util::DeviceExt;
use glam::{Mat4, Vec2, Vec3};

use crate::app::command::Command;
use crate::app::scene::Scene;
use crate::app::state::State;

const SHADER: &str = r#"
struct Uniforms {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,
    // x: 1 for an sRGB target (convert), y: depth bias of lines
    flags: vec4<f32>,
};
@group(0) @binding(0) var<uniform> u: Uniforms;

struct TriOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) front: vec3<f32>,
    @location(2) back: vec3<f32>,
    @location(3) world: vec3<f32>,
};

@vertex
fn vs_tri(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>,
          @location(2) f: vec3<f32>, @location(3) b: vec3<f32>) -> TriOut {
    var o: TriOut;
    o.pos = u.view_proj * vec4<f32>(p, 1.0);
    o.normal = n;
    o.front = f;
    o.back = b;
    o.world = p;
    return o;
}

fn to_target(c: vec3<f32>) -> vec4<f32> {
    if (u.flags.x > 0.5) {
        return vec4<f32>(pow(c, vec3<f32>(2.2)), 1.0);
    }
    return vec4<f32>(c, 1.0);
}

@fragment
fn fs_tri(v: TriOut) -> @location(0) vec4<f32> {
    let view = normalize(u.eye.xyz - v.world);
    var n = normalize(v.normal);
    var base = v.front;
    // The side the normal points away from the eye is the back of the sheet.
    if (dot(n, view) < 0.0) {
        n = -n;
        base = v.back;
    }
    let l = normalize(u.light.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let head = max(dot(n, view), 0.0);
    let h = normalize(l + view);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * 0.12;
    let c = base * (0.28 + 0.42 * diffuse + 0.30 * head) + vec3<f32>(spec);
    return to_target(c);
}

struct LineOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) color: vec3<f32>,
};

@vertex
fn vs_line(@location(0) p: vec3<f32>, @location(1) c: vec3<f32>) -> LineOut {
    var o: LineOut;
    let clip = u.view_proj * vec4<f32>(p, 1.0);
    o.pos = vec4<f32>(clip.xy, clip.z - u.flags.y * clip.w, clip.w);
    o.color = c;
    return o;
}

@fragment
fn fs_line(v: LineOut) -> @location(0) vec4<f32> {
    return to_target(v.color);
}
"#;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    flags: [f32; 4],
}

/// GPU resources of the 3D view (in `callback_resources`).
pub struct Resources {
    tri_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    triangles: Option<(wgpu::Buffer, u32)>,
    lines: Option<(wgpu::Buffer, u32)>,
    version: u64,
    srgb: bool,
}

/// Depth format of the window (eframe `depth_buffer: 32`).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Creates the pipelines and puts them into the renderer's callback resources.
pub fn init(rs: &egui_wgpu::RenderState) {
    let device = &rs.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("foldmat-3d"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("foldmat-3d-uniforms"),
        size: std::mem::size_of::<Uniforms>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("foldmat-3d-bgl"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("foldmat-3d-bg"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniforms.as_entire_binding(),
        }],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("foldmat-3d-layout"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let target = rs.target_format;
    let make = |vs: &str,
                fs: &str,
                attrs: &[wgpu::VertexAttribute],
                stride: u64,
                topology: wgpu::PrimitiveTopology| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(vs),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some(vs),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: stride,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: attrs,
                })],
                compilation_options: wgpu::PipelineCompilationOptions::default(),
            },
            primitive: wgpu::PrimitiveState {
                topology,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(fs),
                targets: &[Some(wgpu::ColorTargetState {
                    format: target,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
                compilation_options: wgpu::PipelineCompilationOptions::default(),
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let tri_pipeline = make(
        "vs_tri",
        "fs_tri",
        &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Float32x3],
        12 * 4,
        wgpu::PrimitiveTopology::TriangleList,
    );
    let line_pipeline = make(
        "vs_line",
        "fs_line",
        &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
        6 * 4,
        wgpu::PrimitiveTopology::LineList,
    );
    rs.renderer.write().callback_resources.insert(Resources {
        tri_pipeline,
        line_pipeline,
        uniforms,
        bind_group,
        triangles: None,
        lines: None,
        version: 0,
        srgb: target.is_srgb(),
    });
}

/// One frame's draw of the 3D view.
struct Draw {
    view_proj: Mat4,
    eye: Vec3,
    scene: Option<(u64, Arc<Scene>)>,
}

impl CallbackTrait for Draw {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(r) = resources.get_mut::<Resources>() else {
            return Vec::new();
        };
        let u = Uniforms {
            view_proj: self.view_proj.to_cols_array_2d(),
            eye: self.eye.extend(1.0).to_array(),
            light: [0.35, -0.5, 0.8, 0.0],
            flags: [if r.srgb { 1.0 } else { 0.0 }, 2e-5, 0.0, 0.0],
        };
        queue.write_buffer(&r.uniforms, 0, bytemuck::bytes_of(&u));
        if let Some((version, scene)) = &self.scene
            && *version != r.version
        {
            r.version = *version;
            let upload = |data: &[u8], n: usize| -> Option<(wgpu::Buffer, u32)> {
                (n > 0).then(|| {
                    (
                        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                            label: Some("foldmat-3d-vertices"),
                            contents: data,
                            usage: wgpu::BufferUsages::VERTEX,
                        }),
                        n as u32,
                    )
                })
            };
            r.triangles = upload(
                bytemuck::cast_slice(&scene.triangles),
                scene.triangles.len(),
            );
            r.lines = upload(bytemuck::cast_slice(&scene.lines), scene.lines.len());
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(r) = resources.get::<Resources>() else {
            return;
        };
        pass.set_bind_group(0, &r.bind_group, &[]);
        if let Some((buf, n)) = &r.triangles {
            pass.set_pipeline(&r.tri_pipeline);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..*n, 0..1);
        }
        if let Some((buf, n)) = &r.lines {
            pass.set_pipeline(&r.line_pipeline);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..*n, 0..1);
        }
    }
}

/// The 3D panel: keeps the CPU scene and rebuilds it when what it shows changes.
#[derive(Default)]
pub struct View3d {
    key: Option<SceneKey>,
    scene: Option<Arc<Scene>>,
    version: u64,
    /// Seconds the last scene rebuild took.
    pub rebuild_s: f64,
}

#[derive(Clone, Copy, PartialEq)]
struct SceneKey {
    generation: u64,
    step: usize,
    steps: usize,
    tiles: [usize; 2],
    color_mode: crate::app::state::ColorMode,
    wireframe: bool,
    show_creases: bool,
    /// The sheet scene's version when it is shown.
    sheet: Option<u64>,
}

impl View3d {
    /// Draws the view into `ui`'s remaining space and pushes camera commands.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        session: &mut crate::app::Session,
        cmds: &mut Vec<Command>,
    ) {
        let st: &State = &session.state;
        let key = SceneKey {
            generation: st.mesh_generation,
            step: st.selected_step,
            steps: st.trajectory.len().min(st.selected_step + 1),
            tiles: st.view.tiles,
            color_mode: st.view.color_mode,
            wireframe: st.view.wireframe,
            show_creases: st.view.show_creases,
            sheet: session
                .sheet
                .controls
                .shown
                .then_some(session.sheet.version),
        };
        if self.key != Some(key) {
            let t = std::time::Instant::now();
            self.key = Some(key);
            let field = session.field();
            let st = &session.state;
            let sh = &session.sheet;
            self.scene = if sh.controls.shown {
                // The plate, and the native tiles when they were solved under this load.
                let load = sh
                    .controls
                    .preset
                    .load(sh.controls.amount, sh.controls.direction_deg);
                let mut layers = Vec::new();
                if let Some(n) = sh.native_result.as_ref().filter(|n| n.load == load) {
                    layers.push((&n.positions[..], &n.triangles[..], crate::app::scene::FRONT));
                }
                if let Some((x, t)) = sh.plate_mesh() {
                    layers.push((x, t, crate::app::scene::PLATE));
                }
                (!layers.is_empty())
                    .then(|| Arc::new(crate::app::scene::sheet_scene(&layers, st.view.wireframe)))
            } else {
                match (st.mesh.as_deref(), st.selected_config()) {
                    (Some(mesh), Some(config)) => Some(Arc::new(crate::app::scene::build_scene(
                        mesh,
                        &config,
                        &st.view,
                        field.as_deref(),
                    ))),
                    _ => None,
                }
            };
            self.version += 1;
            self.rebuild_s = t.elapsed().as_secs_f64();
        }
        let st = &session.state;
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), egui::Sense::drag());
        ui.painter()
            .rect_filled(rect, 0.0, egui::Color32::from_rgb(248, 248, 250));
        let sheet_drag = session.sheet.controls.shown && ui.input(|i| i.modifiers.ctrl);
        if response.dragged() && sheet_drag {
            // Ctrl + drag: the load handle; up increases the preset's amount.
            let c = &session.sheet.controls;
            let (lo, hi) = c.preset.range();
            let per_px = (hi - lo) / rect.height().max(1.0) as f64;
            let a = c.amount - response.drag_delta().y as f64 * per_px;
            cmds.push(Command::Sheet(crate::app::sheet::SheetCommand::SetAmount(
                a,
            )));
        } else if response.dragged() {
            let d = response.drag_delta();
            let d = Vec2::new(d.x, d.y);
            let pan = response.dragged_by(egui::PointerButton::Secondary)
                || response.dragged_by(egui::PointerButton::Middle)
                || ui.input(|i| i.modifiers.shift);
            cmds.push(if pan {
                Command::Pan(d, rect.height())
            } else {
                Command::Orbit(d)
            });
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                cmds.push(Command::Zoom((scroll * 0.003).exp()));
            }
        }
        if response.double_clicked() {
            cmds.push(Command::ResetCamera);
        }
        let Some(scene) = &self.scene else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                st.validation
                    .as_deref()
                    .map_or("no mesh".to_string(), |v| format!("no mesh: {v}")),
                egui::FontId::proportional(13.0),
                egui::Color32::DARK_RED,
            );
            return;
        };
        let cam = st.view.camera;
        let aspect = rect.width() / rect.height().max(1.0);
        // The scene goes with every frame's callback (an Arc, no copy); `prepare` uploads it
        // when its version is new to the GPU resources. Sending it only once lost it when the
        // first frame's callback never ran (the window's first frame), so the flat sheet
        // showed only after the next fold step or edit.
        let upload = Some((self.version, scene.clone()));
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            Draw {
                view_proj: cam.view_projection(aspect),
                eye: cam.eye(),
                scene: upload,
            },
        ));
        // Legend.
        let painter = ui.painter_at(rect);
        let mut y = rect.top() + 8.0;
        let mut line = |text: String, color: egui::Color32| {
            painter.text(
                egui::pos2(rect.left() + 8.0, y),
                egui::Align2::LEFT_TOP,
                text,
                egui::FontId::proportional(12.0),
                color,
            );
            y += 16.0;
        };
        let step = st.trajectory.steps.get(st.selected_step);
        let sh = &session.sheet;
        if sh.controls.shown {
            let c = sh.controls;
            line(
                format!(
                    "sheet of step {} | {} x {} tiles | plate {} triangles | {}",
                    st.selected_step,
                    c.tiles[0],
                    c.tiles[1],
                    sh.plate_mesh().map_or(0, |m| m.1.len()),
                    c.preset.load(c.amount, c.direction_deg)
                ),
                egui::Color32::from_gray(40),
            );
            line(
                "homogenized plate".into(),
                super::color(crate::app::scene::PLATE, 0.8),
            );
            if sh.native_result.is_some() {
                line(
                    "native tiles".into(),
                    super::color(crate::app::scene::FRONT, 0.8),
                );
            }
        } else {
            line(
                format!(
                    "step {} | folding magnitude {:.1} deg | {} x {} tiles",
                    st.selected_step,
                    step.map_or(0.0, |s| s.fold_magnitude_deg),
                    st.view.tiles[0],
                    st.view.tiles[1]
                ),
                egui::Color32::from_gray(40),
            );
            match (st.view.color_mode, scene.field_range) {
                (crate::app::state::ColorMode::MembraneStrain, Some((_, max))) => line(
                    format!("colour: membrane strain 0 .. {max:.2e}"),
                    egui::Color32::from_gray(40),
                ),
                (crate::app::state::ColorMode::BendingEnergy, Some((_, max))) => line(
                    format!("colour: bending energy 0 .. {max:.2e} J/m\u{b2}"),
                    egui::Color32::from_gray(40),
                ),
                _ => {
                    line("front".into(), super::color(crate::app::scene::FRONT, 0.8));
                    line("back".into(), super::color(crate::app::scene::BACK, 0.9));
                }
            }
        }
        painter.text(
            egui::pos2(rect.left() + 8.0, rect.bottom() - 8.0),
            egui::Align2::LEFT_BOTTOM,
            if session.sheet.controls.shown {
                "ctrl + drag up/down: load handle | drag: orbit | right drag / shift: pan | wheel: zoom"
            } else {
                "drag: orbit | right drag / shift: pan | wheel: zoom | double click: reset"
            },
            egui::FontId::proportional(11.0),
            egui::Color32::from_gray(120),
        );
    }
}
