//! Errors of the trace module: requests the tracer refuses, maps it cannot trace, and traces
//! stopped on request.
use super::heightfield::HeightfieldError;
use thiserror::Error;

/// Why a trace (or a draw of ray paths) did not give a result.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TraceError {
    /// A parameter out of its physical or practical range (the message names it and its range),
    /// or a heightfield built for another edge mode than the request's.
    #[error("invalid trace parameter: {0}")]
    InvalidParameter(String),
    /// More ray paths asked for than [`MAX_PATHS`](crate::trace::MAX_PATHS).
    #[error(
        "invalid trace parameter: at most {max} ray paths can be drawn, {requested} were asked for",
        max = crate::trace::MAX_PATHS
    )]
    TooManyPaths { requested: usize },
    /// The map cannot be traced.
    #[error(transparent)]
    Surface(#[from] HeightfieldError),
    /// The trace was stopped through its cancel flag.
    #[error("the trace was cancelled")]
    Cancelled,
}
