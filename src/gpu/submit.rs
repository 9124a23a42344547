//! What one submission waits on and signals besides its fence. Offscreen frames need no
//! semaphore (their fence is all the host waits for); a window's frames wait for the swapchain
//! image to be acquired and signal that rendering finished before it is presented
//! (docs/viewer.md, "Presentation path").

use ash::vk;

/// What one submission waits on before the given stages run, and signals when it completes.
#[derive(Clone, Copy, Debug, Default)]
pub struct Semaphores<'a> {
    /// Each semaphore blocks only the stages paired with it, not the whole submission.
    pub wait: &'a [(vk::Semaphore, vk::PipelineStageFlags2)],
    /// Signalled once every command of the submission has completed.
    pub signal: &'a [vk::Semaphore],
}
