//! The frame hands its shared inputs (the camera depth-stencil, the CPU G-buffer) only to the
//! techniques whose row declares them, so the registry tells the truth about what each reads.

use penumbra::technique::{FrameContext, FrameInput, FrameResources, Technique, TechniqueDesc};
use penumbra::{Error, FrameSettings, Params, Renderer};
use penumbra_gpu::GpuContext;

/// Reads the camera depth-stencil when built and the CPU G-buffer in every frame.
struct Reader;

impl Technique for Reader {
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, _light: usize) -> Result<(), Error> {
        ctx.cpu_gbuffer().map(|_| ())
    }
}

fn construct<'a>(_: &Params, setup: &FrameResources<'a>) -> Result<Box<dyn Technique + 'a>, Error> {
    setup.camera_depth_stencil()?;
    Ok(Box::new(Reader))
}

fn desc(name: &'static str, frame_inputs: &'static [FrameInput]) -> TechniqueDesc {
    TechniqueDesc {
        name,
        description: "test",
        params: &[],
        rules: &[],
        debug_aovs: &[],
        frame_inputs,
        materials: penumbra::MaterialHandling { cutouts: "test", translucent: "test" },
        shaders: Vec::new,
        check_scene: penumbra::technique::any_scene,
        applies: penumbra::technique::always_applies,
        baseline: false,
        quick: &[],
        construct,
    }
}

static UNDECLARED: std::sync::LazyLock<TechniqueDesc> = std::sync::LazyLock::new(|| desc("undeclared", &[]));
static DEPTH_ONLY: std::sync::LazyLock<TechniqueDesc> = std::sync::LazyLock::new(|| desc("depth_only", &[FrameInput::CameraDepthStencil]));
static BOTH: std::sync::LazyLock<TechniqueDesc> =
    std::sync::LazyLock::new(|| desc("both", &[FrameInput::CameraDepthStencil, FrameInput::CpuGbuffer]));

#[test]
fn undeclared_frame_inputs_are_errors() {
    let gpu = GpuContext::new().unwrap();
    let scene = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
    let renderer = Renderer::new(&gpu, &scene, &FrameSettings { width: 16, height: 16, camera: 0, spp: 1, seed: 0, terminator: Default::default() }).unwrap();
    let built = |desc: &'static TechniqueDesc| desc.build(desc.parse(&[]).unwrap(), &renderer);
    let e = built(&UNDECLARED).err().expect("the depth-stencil is not declared");
    assert!(e.to_string().contains("camera depth-stencil") && e.to_string().contains("undeclared"), "{e}");
    let mut depth_only = built(&DEPTH_ONLY).unwrap();
    let e = renderer.render(&mut depth_only).err().expect("the CPU G-buffer is not declared");
    assert!(e.to_string().contains("G-buffer on the CPU"), "{e}");
    let mut both = built(&BOTH).unwrap();
    renderer.render(&mut both).unwrap();
}
