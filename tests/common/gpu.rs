//! Vulkan contexts for tests: validation is always on, and a test ends by proving that the
//! layer said nothing.

use std::sync::Arc;

use marionette::gpu::{Context, ContextOptions, Validation, ValidationCounter};

/// A context with `VK_LAYER_KHRONOS_validation` (plus synchronization validation when asked).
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
