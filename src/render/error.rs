//! The render layer's error: why a scene, one of its materials or its camera cannot be used.

/// Why a scene could not be loaded: a message naming the file (and line, where known).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SceneError(pub String);
