//! Learning (paper §4.1–4.2; DESIGN §8): what a solved reaching task leaves behind, how a
//! new task is matched to remembered ones, and how a remembered path guides a new search.
//!
//! - [`record`]: a [`TaskRecord`] of a solved plan, relative to the body (the memory file
//!   itself is the Python package's, one SQLite file: docs/task-memory.md);
//! - [`linefit`]: line and plane fits and the line-tracking segmentation;
//! - [`attractors`]: a plan's hand path, its attractors, their validation;
//! - [`similarity`]: dist(T, T′), term by term;
//! - [`retrieval`]: the current task's queries, records' keys, blocked attractor segments;
//! - [`guided`]: [`AttractorSampler`], the sampling seam's attractor-guided implementation;
//! - [`relocation`]: §4.3.4, a demonstration's segments as constrained attractors of a
//!   relocation (the carry skill between them), and the relocation's planning.

pub mod attractors;
pub mod guided;
pub mod linefit;
pub mod record;
pub mod relocation;
pub mod retrieval;
pub mod similarity;

pub use attractors::{extract, segment_valid, validate, HandPath};
pub use guided::{AttractorSampler, GuideSettings};
pub use linefit::{fit_line, fit_plane, segment_by_lines, LineFit, PlaneFit};
pub use record::{body_frame, Mobility, MobilityStep, local_obstacles, model_hash, record_of, RecordSettings, TaskRecord, RECORD_FORMAT, RECORD_VERSION};
pub use relocation::{pieces, plan_relocation, read_segments, DemoSegment, Piece, SegmentKind};
pub use retrieval::{blocked_segments, hint_of, key_of, placed_path, queries, sampler_of, Query};
pub use similarity::{distance, Distance, SimilarityWeights, TaskKey};
