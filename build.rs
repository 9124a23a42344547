//! Compiles every GLSL shader under `shaders/` to SPIR-V with shaderc (glslang).
//!
//! Files ending in `.vert`, `.frag` or `.comp` are compiled; `.glsl` files are include-only.
//! The SPIR-V lands in `$OUT_DIR/<file>.spv` and is embedded by `src/gpu/shaders.rs` with
//! `include_bytes!`. A shader error stops the build with glslang's own `file:line` message.

use std::path::{Path, PathBuf};

fn main() {
    let shader_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed={}", shader_dir.display());

    let mut entries: Vec<PathBuf> = std::fs::read_dir(&shader_dir)
        .unwrap_or_else(|e| fail(&format!("cannot read {}: {e}", shader_dir.display())))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();

    let compiler = shaderc::Compiler::new().unwrap_or_else(|e| {
        fail(&format!(
            "shaderc: cannot create a compiler (is libshaderc-dev installed?): {e}"
        ))
    });
    let mut failures = Vec::new();
    for path in &entries {
        println!("cargo:rerun-if-changed={}", path.display());
        let kind = match path.extension().and_then(|e| e.to_str()) {
            Some("vert") => shaderc::ShaderKind::Vertex,
            Some("frag") => shaderc::ShaderKind::Fragment,
            Some("comp") => shaderc::ShaderKind::Compute,
            _ => continue, // includes (.glsl) and anything else
        };
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let source = std::fs::read_to_string(path)
            .unwrap_or_else(|e| fail(&format!("cannot read {}: {e}", path.display())));
        let options = options(&shader_dir);
        // The display name is the path relative to the crate, so messages read `shaders/x.vert:12: ...`.
        let display = format!("shaders/{name}");
        match compiler.compile_into_spirv(&source, kind, &display, "main", Some(&options)) {
            Ok(artifact) => {
                let spv = out_dir.join(format!("{name}.spv"));
                std::fs::write(&spv, artifact.as_binary_u8())
                    .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", spv.display())));
            }
            Err(e) => failures.push(e.to_string()),
        }
    }
    if !failures.is_empty() {
        fail(&format!(
            "shader compilation failed:\n{}",
            failures.join("\n")
        ));
    }
}

fn options(shader_dir: &Path) -> shaderc::CompileOptions<'static> {
    let mut options = shaderc::CompileOptions::new().expect("shaderc options");
    // Vulkan 1.3 gives SPIR-V 1.6; `Vulkan1_4` silently yields SPIR-V 1.0 with Debian's
    // libshaderc (docs/architecture.md, "Shaders").
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    options.set_source_language(shaderc::SourceLanguage::GLSL);
    options.set_warnings_as_errors();
    options.set_generate_debug_info();
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    let dir = shader_dir.to_path_buf();
    options.set_include_callback(move |requested, _kind, _from, _depth| {
        let path = dir.join(requested);
        println!("cargo:rerun-if-changed={}", path.display());
        std::fs::read_to_string(&path)
            .map(|content| shaderc::ResolvedInclude {
                resolved_name: format!("shaders/{requested}"),
                content,
            })
            .map_err(|e| format!("cannot include {}: {e}", path.display()))
    });
    options
}

fn fail(message: &str) -> ! {
    eprintln!("{message}");
    std::process::exit(1);
}
