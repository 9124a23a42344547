//! Vulkan contexts for tests: validation is always on, and a test ends by proving that the
//! layer said nothing.
//!
//! A test hands its GPU work to [`with_validated_context`] as a closure. The harness owns the
//! order that matters: every object the closure made is dropped when it returns, then the
//! context (so the layer's leak check at `vkDestroyDevice` runs), then the count is asserted.
//! A test cannot forget the drop or the assertion, and cannot keep a GPU object past the check.

use std::sync::Arc;

use marionette::gpu::{Context, ContextOptions, Validation, ValidationCounter};

/// A context with `VK_LAYER_KHRONOS_validation` (plus synchronization validation when asked).
///
/// Prefer [`with_validated_context`], which also destroys the context and asserts it clean.
pub fn validated_context(validation: Validation) -> (Arc<Context>, Arc<ValidationCounter>) {
    assert!(validation.enabled(), "tests always validate");
    let ctx = match Context::new(&ContextOptions {
        validation,
        device: None,
    }) {
        Ok(ctx) => ctx,
        Err(e) => panic!("cannot create a validated Vulkan context: {e}\n(run `make deps`)"),
    };
    let counter = ctx.validation_counter();
    (ctx, counter)
}

/// Runs `body` on a fresh context with the validation layer, destroys the context, then asserts
/// that the layer sent no warning or error, naming `what` if it did. Returns `body`'s result,
/// which may hold images and figures but no GPU object: one that escapes the body would keep the
/// device alive past the leak check, so it fails the test (see [`messages_after_destruction`]).
pub fn with_validated_context<R>(
    validation: Validation,
    what: &str,
    body: impl FnOnce(&Arc<Context>) -> R,
) -> R {
    let (result, counter) = messages_after_destruction(validation, what, body);
    assert_validation_clean(&counter, what);
    result
}

/// Runs `body` on a fresh validated context and destroys the context; returns `body`'s result
/// and the counter as it stands after `vkDestroyDevice`, for the one test that expects messages
/// (a deliberate leak). Every other test uses [`with_validated_context`].
///
/// Panics, naming `what`, when the context outlives the body: a GPU object (each holds an
/// `Arc<Context>`) or a clone of the `Arc` returned inside `R` would postpone the device's
/// destruction, and with it the leak report, past the point where the counter is read.
#[must_use = "the counter is the point: assert on it"]
pub fn messages_after_destruction<R>(
    validation: Validation,
    what: &str,
    body: impl FnOnce(&Arc<Context>) -> R,
) -> (R, Arc<ValidationCounter>) {
    let (ctx, counter) = validated_context(validation);
    let result = body(&ctx);
    match Arc::try_unwrap(ctx) {
        Ok(ctx) => drop(ctx),
        Err(ctx) => panic!(
            "{what}: {} reference(s) to the Vulkan context outlived the test body; return \
             images and figures, not GPU objects, so the device is destroyed before its \
             validation messages are counted",
            Arc::strong_count(&ctx) - 1
        ),
    }
    (result, counter)
}

/// Asserts that the validation layer sent no warning or error. Call it after every GPU object,
/// the context included, has been dropped: the layer reports leaks when the device is destroyed.
pub fn assert_validation_clean(counter: &ValidationCounter, what: &str) {
    assert_eq!(
        counter.count(),
        0,
        "{what}: the validation layer reported {} message(s):\n{}",
        counter.count(),
        counter.messages().join("\n")
    );
}
