//! The Vulkan layer on raw ash. It knows nothing of skeletons.
