//! The 3D view: the height map as a lit, false-coloured mesh with the lamp disk, its beam and
//! elliptical spot, the specular direction with the receptor's acceptance cone, and the disk
//! receptor, drawn with wgpu inside egui through a paint callback.
//!
//! The scene is rendered offscreen (its own colour texture and depth buffer) in `prepare`, then
//! copied into egui's render pass in `paint`. Orbit: drag; pan: right-drag or shift-drag; zoom:
//! scroll; the lamp: drag the lamp disk itself to sweep θ in the plane of incidence (the pointer is
//! projected onto that plane), alt-drag it to move it over the sphere of lamp positions (θ and φ),
//! or ctrl-drag anywhere (horizontal: azimuth, vertical: polar angle).
//!
//! Optional overlays: a sample of traced ray paths coloured by their number of bounces (a second
//! pipeline with line topology), and the hemisphere of exit directions as a dome of translucent
//! quads coloured by energy (a third pipeline with triangle topology); both reuse the camera
//! uniform.
//!
//! Lengths in the view are the mesh's "view units" (the map's larger half-width is 1); lamp and
//! receptor distances are shortened to at most [`MAX_DISPLAY_DISTANCE`] so they stay on screen.
//!
//! `camera`: the orbit camera and the screen geometry of dragging the lamp; `overlay`: the
//! overlay's vertices and their cache; `gpu`: the pipelines and the paint callback; `interaction`:
//! [`GonioApp`](crate::app::GonioApp)'s drawing of the view and its pointer handling.

mod camera;
mod gpu;
mod interaction;
mod overlay;

pub use camera::{from_ndc, lamp_angles_at, lamp_theta_in_plane_at, to_ndc, wrap_azimuth, Camera};
pub use gpu::View3d;
pub use interaction::{FRAME_ALL_LABEL, HEMISPHERE_LABEL, LAMP_HANDLE_MIN_RADIUS, RAY_PATHS_LABEL};
pub(crate) use overlay::OverlayCache;
pub use overlay::{
    colour_map, dome_colour, drawn_disk_radius, path_colour, DOME_RADIUS, DRAWN_DISK_RADIUS,
    MAX_DISPLAY_DISTANCE,
};
