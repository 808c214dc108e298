//! [`LogOptions`], the tuning of a [`RunLog`](crate::RunLog), and the checks
//! [`RunLog::create`](crate::RunLog::create) makes before it creates anything.

use std::path::Path;

use crate::error::CreateError;
use crate::scene::SceneInfo;

/// The compression of a log's chunks. Every MCAP reader kairos ships or tests (its own
/// reader and recovery, Python `mcap`, Foxglove) reads all three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LogCompression {
    /// zstd at [`LogOptions::compression_level`]: the smallest files.
    #[default]
    Zstd,
    /// lz4 (frame format, the library's fast level): cheaper to write, larger files.
    Lz4,
    /// Uncompressed chunks.
    None,
}

impl LogCompression {
    /// Every choice, in the order of the command line's help.
    pub const ALL: [LogCompression; 3] = [Self::Zstd, Self::Lz4, Self::None];

    /// The name on the command line and in MCAP's chunk records (`""` for none there).
    pub fn name(self) -> &'static str {
        match self {
            Self::Zstd => "zstd",
            Self::Lz4 => "lz4",
            Self::None => "none",
        }
    }
}

/// Tuning of a [`RunLog`](crate::RunLog).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOptions {
    /// The most simulated time a killed run may lose, s: the writer flushes every half
    /// interval and, before each flush, waits until the previous one is on disk (so the
    /// writer thread never lags more than that). Each flush closes a chunk.
    pub flush_interval: f64,
    /// Rate of `/scene`, Hz (simulated time).
    pub scene_rate: f64,
    /// Rate of `/clearance`, Hz (simulated time).
    pub clearance_rate: f64,
    /// Chunk compression.
    pub compression: LogCompression,
    /// zstd level, 0..=22 (zstd only); 0 = the library's default (3). Default 1: the fastest
    /// zstd level (measured 15–25 % faster than 3 here, for ~7 % more bytes).
    pub compression_level: i32,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            flush_interval: 0.5,
            scene_rate: 50.0,
            clearance_rate: 50.0,
            compression: LogCompression::Zstd,
            compression_level: 1,
        }
    }
}

/// Checks the options, the path, the arm names and the scene; nothing is created before.
pub(crate) fn validate(
    path: &Path,
    o: &LogOptions,
    scene: &SceneInfo,
    arm_names: &[String],
) -> Result<(), CreateError> {
    let positive = |field: &'static str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(CreateError::InvalidOption {
                path: path.to_path_buf(),
                field,
                value: v.to_string(),
                reason: "must be positive and finite",
            })
        }
    };
    positive("flush_interval", o.flush_interval)?;
    positive("scene_rate", o.scene_rate)?;
    positive("clearance_rate", o.clearance_rate)?;
    if !(0..=22).contains(&o.compression_level) {
        return Err(CreateError::InvalidOption {
            path: path.to_path_buf(),
            field: "compression_level",
            value: o.compression_level.to_string(),
            reason: "must lie in 0..=22 (0 = zstd default)",
        });
    }
    if path.file_name().is_none() {
        return Err(CreateError::NoFileName {
            path: path.to_path_buf(),
        });
    }
    if path.is_dir() {
        return Err(CreateError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    for (index, name) in arm_names.iter().enumerate() {
        if name.is_empty() || name.contains('/') || name.chars().any(char::is_control) {
            return Err(CreateError::BadArmName {
                path: path.to_path_buf(),
                index,
                name: name.clone(),
            });
        }
        if arm_names[..index].contains(name) {
            return Err(CreateError::DuplicateArm {
                path: path.to_path_buf(),
                name: name.clone(),
            });
        }
    }
    if !scene.arms.is_empty() {
        let scene_names: Vec<String> = scene.arms.iter().map(|a| a.name.clone()).collect();
        if scene_names != arm_names {
            return Err(CreateError::SceneArms {
                path: path.to_path_buf(),
                scene: scene_names,
                arms: arm_names.to_vec(),
            });
        }
    }
    if let Some((field, value)) = scene.non_finite() {
        return Err(CreateError::NonFiniteScene {
            path: path.to_path_buf(),
            field,
            value,
        });
    }
    Ok(())
}
