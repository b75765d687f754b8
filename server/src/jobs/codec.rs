//! Byte encodings of what the job runtime stores: MessagePack for scenes and checkpoints
//! (floats bit-exact) and the FNV-1a hash of request bodies for idempotency keys.

use crate::store::StoreError;
use mlemp_core::Diagnostics;
use serde::{Deserialize, Serialize};

/// A checkpoint as stored: the core's full state. The diagnostics records are appended beside
/// it in batches ([`crate::store::RecordBatch`]), so a checkpoint costs the same at every step.
#[derive(Serialize)]
pub(super) struct CheckpointRef<'a> {
    pub(super) checkpoint: &'a mlemp_core::Checkpoint,
}

#[derive(Deserialize)]
pub(super) struct StoredCheckpoint {
    pub(super) checkpoint: mlemp_core::Checkpoint,
    /// Records stored inside the checkpoint by servers before record batches (read only).
    #[serde(default)]
    pub(super) records: Vec<Diagnostics>,
}

/// MessagePack with named fields (the core's scene uses internally tagged enums and skipped
/// fields, which need a self-describing encoding; floats stay bit-exact).
pub fn to_msgpack<T: Serialize + ?Sized>(v: &T) -> Result<Vec<u8>, StoreError> {
    rmp_serde::to_vec_named(v).map_err(|e| StoreError::Other(format!("encoding: {e}")))
}

/// Decode [`to_msgpack`] output.
pub fn from_msgpack<T: serde::de::DeserializeOwned>(b: &[u8]) -> Result<T, StoreError> {
    rmp_serde::from_slice(b).map_err(|e| StoreError::Other(format!("decoding: {e}")))
}

/// FNV-1a 64 of `bytes` (stable across builds, for idempotency keys).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}
