//! The desktop app (`foldmat view`): state and commands apart from rendering (STYLE item 12).
//!
//! Everything outside [`gui`] compiles without a window and is tested headless:
//!
//! - [`state`]: the serializable app [`State`] (pattern, mesh, fold trajectory, selected step and
//!   mode, view settings, undo history).
//! - [`command`]: every user action as a [`Command`] value, applied after the frame by
//!   [`Session::apply`]; invalid edits are rejected with a message and leave the state unchanged.
//! - [`edit`]: pure pattern edits (add, delete, move with periodic copies, toggle M/V, lattice),
//!   hit testing and snapping.
//! - [`worker`]: folding and analysis on worker threads (channels, cancel flag).
//! - [`session`]: the state plus its workers, autosave and exports; what the window drives.
//! - [`camera`], [`scene`]: orbit camera (glam f32) and the triangle/line lists the 3D view
//!   uploads (tiling, colour modes, front/back colours).
//! - [`params`]: the parameter panel model for parametric pattern families.
//!
//! [`gui`] (cargo feature `app`, on by default) holds the eframe/egui panels and the wgpu
//! paint callback; it only reads the state and emits commands.

pub mod autosave;
pub mod camera;
pub mod command;
pub mod edit;
pub mod fields;
pub mod params;
pub mod refine;
pub mod scene;
pub mod session;
pub mod sheet;
pub mod state;
pub mod worker;

#[cfg(feature = "app")]
pub mod gui;

pub use command::Command;
pub use session::Session;
pub use state::State;

/// Mountain colour (Okabe-Ito vermillion #D55E00), as the analysis plots use.
pub const MOUNTAIN_RGB: [u8; 3] = [0xD5, 0x5E, 0x00];
/// Valley colour (Okabe-Ito blue #0072B2), as the analysis plots use.
pub const VALLEY_RGB: [u8; 3] = [0x00, 0x72, 0xB2];

#[cfg(test)]
mod tests;
