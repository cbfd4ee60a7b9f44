//! penumbra's errors as Python exceptions, with the CLI's text: a device that cannot be had or
//! failed (out of memory, lost) is a `RuntimeError`; a cancelled render a `KeyboardInterrupt`;
//! a file that cannot be written an `OSError`; everything the user asked for that cannot be
//! (parameters, scenes, values) a `ValueError`.

use pyo3::PyErr;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};

/// The exception for `error`, whose message is the CLI's `error:` line without the prefix.
pub fn to_py(error: anyhow::Error) -> PyErr {
    let message = format!("{error:#}");
    for cause in error.chain() {
        let gpu = match cause.downcast_ref::<penumbra::Error>() {
            Some(penumbra::Error::Gpu(e)) => Some(e),
            Some(penumbra::Error::Output { .. }) => return PyOSError::new_err(message),
            Some(penumbra::Error::Trace(penumbra_trace::TraceError::Cancelled)) => return PyKeyboardInterrupt::new_err(message),
            _ => cause.downcast_ref::<penumbra_gpu::GpuError>(),
        };
        match gpu {
            // An image larger than the device allows is a value the user chose.
            Some(penumbra_gpu::GpuError::ImageSize { .. }) => return PyValueError::new_err(message),
            Some(_) => return PyRuntimeError::new_err(message),
            None => {}
        }
        if let Some(penumbra_trace::TraceError::Cancelled) = cause.downcast_ref::<penumbra_trace::TraceError>() {
            return PyKeyboardInterrupt::new_err(message);
        }
        if let Some(penumbra_scene::SceneError::Write { .. }) = cause.downcast_ref::<penumbra_scene::SceneError>() {
            return PyOSError::new_err(message);
        }
        if cause.downcast_ref::<std::io::Error>().is_some() {
            return PyOSError::new_err(message);
        }
    }
    PyValueError::new_err(message)
}

/// `result` with its error as [`to_py`]'s exception.
pub trait IntoPy<T> {
    fn py_err(self) -> Result<T, PyErr>;
}

impl<T, E: Into<anyhow::Error>> IntoPy<T> for Result<T, E> {
    fn py_err(self) -> Result<T, PyErr> {
        self.map_err(|e| to_py(e.into()))
    }
}
