//! Where the rig and the skin meet the GPU: scenes, cameras, passes and output.
