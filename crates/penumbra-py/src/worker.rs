//! Long work off the GIL, with Ctrl-C.
//!
//! Python runs its signal handlers only on the main thread and only while it holds the GIL, so
//! a render that simply released the GIL could not be interrupted. The work runs on a scoped
//! thread instead while the calling thread waits without the GIL in short slices, taking it
//! back between them to let Python check for signals: on KeyboardInterrupt it raises
//! penumbra's cancel flag (the reference tracer, area subdivision and the bakes poll it),
//! waits for the work to stop, lowers the flag and raises the KeyboardInterrupt.

use pyo3::prelude::*;
use std::sync::mpsc;
use std::time::Duration;

/// How often the waiting thread lets Python look for signals.
const SIGNAL_SLICE: Duration = Duration::from_millis(50);

/// Runs `work` without the GIL, cancellable with Ctrl-C; its error becomes the exception
/// [`crate::errors::to_py`] names.
pub fn run<T: Send>(py: Python<'_>, work: impl FnOnce() -> anyhow::Result<T> + Send) -> PyResult<T> {
    let (sender, receiver) = mpsc::channel();
    // Only this thread receives; the Mutex makes the receiver shareable with `detach`'s closure.
    let receiver = std::sync::Mutex::new(receiver);
    std::thread::scope(|scope| {
        scope.spawn(move || {
            // The receiver waits for this send; it cannot be gone before the scope ends.
            let _ = sender.send(work());
        });
        let mut interrupt: Option<PyErr> = None;
        let result = loop {
            match py.detach(|| receiver.lock().expect("only this thread locks it").recv_timeout(SIGNAL_SLICE)) {
                Ok(result) => break result,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if interrupt.is_none()
                        && let Err(e) = py.check_signals()
                    {
                        penumbra::cancel::request();
                        interrupt = Some(e);
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    // The work panicked; the scope re-raises its panic, which PyO3 turns into
                    // a PanicException.
                    break Err(anyhow::anyhow!("the render thread panicked"));
                }
            }
        };
        if let Some(interrupt) = interrupt {
            penumbra::cancel::clear();
            return Err(interrupt);
        }
        result.map_err(crate::errors::to_py)
    })
}
