//! The foundation: an offscreen frame on the validation layer, the harness that compares it, and
//! the errors a user sees when Vulkan is missing.

mod common;

use common::gpu::{messages_after_destruction, with_validated_context};
use common::reference::{Tolerance, assert_matches_reference, driver_string};
use marionette::gpu::Validation;
use marionette::render::first_scene::render_first_scene;

#[test]
fn first_scene_matches_reference_with_zero_validation_messages() {
    let (driver, image) = with_validated_context(Validation::On, "first scene", |ctx| {
        let image = render_first_scene(ctx, 256, 256).expect("render the first scene");
        (driver_string(ctx.info()), image)
    });
    assert_matches_reference("first_scene", &image, &driver, Tolerance::default());
}

#[test]
fn first_scene_is_clean_under_synchronization_validation() {
    let image = with_validated_context(
        Validation::Synchronization,
        "first scene, synchronization validation",
        |ctx| render_first_scene(ctx, 320, 256).expect("render the first scene"),
    );
    assert_eq!(image.dimensions(), (320, 256), "any target size renders");
}

#[test]
fn first_scene_draws_the_lit_torus_over_the_background() {
    // Independent of the reference: the centre of the frame is background seen through the
    // torus hole or lit surface, and the corners are the plain background colour.
    let image = with_validated_context(Validation::On, "first scene", |ctx| {
        render_first_scene(ctx, 256, 256).expect("render")
    });
    let corner = image.get_pixel(0, 0);
    // BACKGROUND = (0.045, 0.05, 0.06) linear -> sRGB 8-bit: 59, 63, 68 (hand-computed with the sRGB curve).
    for (c, expected) in [59u8, 63, 68].into_iter().enumerate() {
        assert!(
            corner[c].abs_diff(expected) <= 1,
            "corner {corner:?} is the background"
        );
    }
    let lit = image.pixels().filter(|p| p[0] > 120).count();
    assert!(
        lit > 256 * 256 / 20,
        "a lit surface covers at least 5% of the frame ({lit} px)"
    );
}

#[test]
fn injected_leak_is_caught_by_the_validation_counter() {
    use ash::vk;
    let (_leaked, counter) = messages_after_destruction(Validation::On, "leaked sampler", |ctx| {
        let info = vk::SamplerCreateInfo::default();
        // SAFETY: a valid sampler create info on a live device. The sampler is deliberately
        // never destroyed: the layer must report it when the device is destroyed.
        unsafe { ctx.device().create_sampler(&info, None) }.expect("create sampler")
    });
    assert!(
        counter.count() > 0,
        "a leaked VkSampler must produce a validation message at vkDestroyDevice"
    );
    assert!(
        counter.messages().iter().any(|m| m.contains("VkSampler")),
        "the message names the leaked object: {:?}",
        counter.messages()
    );
}

#[test]
fn a_gpu_object_kept_past_the_body_fails_the_test() {
    // The renderer-side wrappers hold an `Arc<Context>`; a clone of it stands in for one. Kept
    // alive, it would postpone vkDestroyDevice, and the leak report, past the count.
    let escaped = std::panic::catch_unwind(|| {
        with_validated_context(Validation::On, "escaping context", |ctx| ctx.clone())
    });
    let Err(payload) = escaped else {
        panic!("an escaped context must fail the test");
    };
    let message = payload
        .downcast_ref::<String>()
        .cloned()
        .unwrap_or_default();
    assert!(
        message.contains("escaping context: 1 reference(s) to the Vulkan context outlived"),
        "the failure names the test's label and the cause: {message:?}"
    );
}

#[test]
fn test_name_is_the_enclosing_functions_name() {
    assert_eq!(test_name!(), "test_name_is_the_enclosing_functions_name");
    // Inside a closure, still the function's name: a closure is not an item, so the helper
    // the macro declares lives in the function's scope.
    let from_closure = || test_name!();
    assert_eq!(from_closure(), "test_name_is_the_enclosing_functions_name");
}

fn marionette() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
}

#[test]
fn without_a_driver_the_binary_names_mesa_vulkan_drivers_and_exits_non_zero() {
    let output = marionette()
        .arg("info")
        .env("VK_DRIVER_FILES", "/nonexistent")
        .env("VK_ICD_FILENAMES", "/nonexistent")
        .output()
        .expect("run marionette");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "exit status is non-zero");
    assert_eq!(
        output.status.code(),
        Some(1),
        "a clean error exit, not a signal: {stderr}"
    );
    assert!(
        stderr.contains("mesa-vulkan-drivers"),
        "names the package: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "no panic: {stderr}");
}

#[test]
fn info_shows_the_device_and_the_limits_marionette_depends_on() {
    let output = marionette().arg("info").output().expect("run marionette");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for needle in [
        "llvmpipe",
        "maxUniformBufferRange",
        "minUniformBufferOffsetAlignment",
        "maxPushConstantsSize",
        "maxStorageBufferRange",
        "timestampPeriod",
        "timestamps",
        "memory types",
    ] {
        assert!(stdout.contains(needle), "info prints {needle:?}:\n{stdout}");
    }
    // lavapipe's limits (docs/architecture.md, "The platform").
    assert!(stdout.contains("65536 bytes (1024 mat4)"), "{stdout}");
}
