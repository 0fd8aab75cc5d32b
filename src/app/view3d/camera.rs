//! The orbit camera of the 3D view and the screen geometry of dragging the lamp: projections,
//! eye rays, and the lamp angles under the pointer.

use eframe::egui;
use glam::{Mat4, Vec3, Vec4};

/// Orbit camera around the map centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Azimuth of the eye around +z, radians.
    pub yaw: f32,
    /// Elevation of the eye above the map plane, radians.
    pub pitch: f32,
    pub distance: f32,
    pub pan: [f32; 2],
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            yaw: -2.2,
            pitch: 0.55,
            distance: 5.5,
            pan: [0.0, 0.0],
        }
    }
}

impl Camera {
    fn eye_and_target(&self) -> (Vec3, Vec3) {
        let target = Vec3::new(self.pan[0], self.pan[1], 0.0);
        let direction = Vec3::new(
            self.pitch.cos() * self.yaw.cos(),
            self.pitch.cos() * self.yaw.sin(),
            self.pitch.sin(),
        );
        (target + direction * self.distance, target)
    }

    /// Projection times view for an aspect ratio (width / height).
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        let (eye, target) = self.eye_and_target();
        let projection = Mat4::perspective_rh(0.7, aspect.max(0.01), 0.05, 100.0);
        projection * Mat4::look_at_rh(eye, target, Vec3::Z)
    }

    /// The camera turned the same way, centred on the map, at the nearest distance (up to 60 view
    /// units) that shows every point within `margin` of the view's centre in normalised device
    /// coordinates (1: the edges).
    pub fn framing(&self, aspect: f32, points: &[Vec3], margin: f32) -> Camera {
        let at = |distance: f32| Camera {
            distance,
            pan: [0.0, 0.0],
            ..*self
        };
        let fits = |distance: f32| {
            let camera = at(distance);
            points.iter().all(|point| {
                camera
                    .project(aspect, *point)
                    .is_some_and(|[x, y]| x.abs() <= margin && y.abs() <= margin)
            })
        };
        let (mut near, mut far) = (0.5f32, 60.0f32);
        if !fits(far) {
            return at(far);
        }
        for _ in 0..40 {
            let middle = 0.5 * (near + far);
            if fits(middle) {
                far = middle;
            } else {
                near = middle;
            }
        }
        at(far)
    }

    /// Normalised device coordinates (x right, y up, in [-1, 1] on screen) of a view-space point,
    /// or None behind the eye.
    pub fn project(&self, aspect: f32, point: Vec3) -> Option<[f32; 2]> {
        let clip = self.view_projection(aspect) * point.extend(1.0);
        (clip.w > 1e-6).then(|| [clip.x / clip.w, clip.y / clip.w])
    }

    /// The eye ray through a point of the screen (normalised device coordinates): origin and unit
    /// direction in view space.
    pub fn ray_through(&self, aspect: f32, ndc: [f32; 2]) -> Option<(Vec3, Vec3)> {
        let inverse = self.view_projection(aspect).inverse();
        let unproject = |depth: f32| {
            let p = inverse * Vec4::new(ndc[0], ndc[1], depth, 1.0);
            (p.w.abs() > 1e-12).then(|| p.truncate() / p.w)
        };
        let (near, far) = (unproject(0.0)?, unproject(1.0)?);
        let direction = (far - near).normalize_or_zero();
        (direction != Vec3::ZERO).then_some((near, direction))
    }
}

/// Screen point to normalised device coordinates of `rect`.
pub fn to_ndc(rect: egui::Rect, pos: egui::Pos2) -> [f32; 2] {
    [
        (pos.x - rect.left()) / rect.width().max(1.0) * 2.0 - 1.0,
        1.0 - (pos.y - rect.top()) / rect.height().max(1.0) * 2.0,
    ]
}

/// Normalised device coordinates of `rect` to a screen point.
pub fn from_ndc(rect: egui::Rect, ndc: [f32; 2]) -> egui::Pos2 {
    egui::pos2(
        rect.left() + (ndc[0] + 1.0) * 0.5 * rect.width(),
        rect.top() + (1.0 - ndc[1]) * 0.5 * rect.height(),
    )
}

/// The lamp angles (theta, phi in degrees) that put the lamp's centre under the pointer: the eye
/// ray through `ndc` meets the sphere of lamp positions (radius `radius` around the map centre);
/// of its two crossings the one nearer the lamp's current position `current` is taken, so the lamp
/// follows the pointer continuously; a ray that misses the sphere takes its closest point. Positions
/// below the map plane clamp to grazing incidence (89.9 degrees).
pub fn lamp_angles_at(
    camera: &Camera,
    aspect: f32,
    ndc: [f32; 2],
    radius: f32,
    current: Vec3,
) -> Option<(f64, f64)> {
    let (origin, direction) = camera.ray_through(aspect, ndc)?;
    let b = origin.dot(direction);
    let c = origin.length_squared() - radius * radius;
    let discriminant = b * b - c;
    let point = if discriminant >= 0.0 {
        let root = discriminant.sqrt();
        [-b - root, -b + root]
            .into_iter()
            .filter(|t| *t > 0.0)
            .map(|t| origin + direction * t)
            .min_by(|p, q| {
                p.distance_squared(current)
                    .total_cmp(&q.distance_squared(current))
            })?
    } else {
        (origin - direction * b).normalize_or_zero() * radius
    };
    let length = point.length();
    if length.is_nan() || length <= 0.0 {
        return None;
    }
    let theta = (point.z.max(0.0) as f64 / length as f64)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
        .clamp(0.0, 89.9);
    let phi = wrap_azimuth((point.y as f64).atan2(point.x as f64).to_degrees());
    Some((theta, phi))
}

/// The lamp polar angle (degrees) that puts the lamp under the pointer while it stays in its plane
/// of incidence (azimuth `phi_deg`): the eye ray through `ndc` meets that vertical plane, and the
/// point's angle from the normal on the lamp's side is θ (clamped to 0..89.9; the far side of the
/// normal gives 0). A ray along the plane gives None. Dragging by it sweeps θ alone, as a
/// goniometer's arm does.
pub fn lamp_theta_in_plane_at(
    camera: &Camera,
    aspect: f32,
    ndc: [f32; 2],
    phi_deg: f64,
) -> Option<f64> {
    let (origin, direction) = camera.ray_through(aspect, ndc)?;
    let (sin_phi, cos_phi) = phi_deg.to_radians().sin_cos();
    // The plane of incidence holds z and h = (cos phi, sin phi, 0); its normal is across it.
    let across = Vec3::new(-sin_phi as f32, cos_phi as f32, 0.0);
    let along = Vec3::new(cos_phi as f32, sin_phi as f32, 0.0);
    let denominator = direction.dot(across);
    if denominator.abs() < 1e-6 {
        return None;
    }
    let t = -origin.dot(across) / denominator;
    if t <= 0.0 {
        return None;
    }
    let point = origin + direction * t;
    let (u, w) = (point.dot(along) as f64, point.z as f64);
    if !(u.is_finite() && w.is_finite()) {
        return None;
    }
    Some(u.atan2(w).to_degrees().clamp(0.0, 89.9))
}

/// An azimuth in degrees brought to (-180, 180], so that it never jumps from 359.9 to 0 on screen.
pub fn wrap_azimuth(phi_deg: f64) -> f64 {
    let wrapped = (phi_deg + 180.0).rem_euclid(360.0) - 180.0;
    if wrapped == -180.0 {
        180.0
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_looks_at_the_target() {
        let camera = Camera::default();
        let clip = camera.view_projection(1.5) * glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
        let ndc = clip / clip.w;
        assert!(ndc.x.abs() < 1e-5 && ndc.y.abs() < 1e-5 && (0.0..1.0).contains(&ndc.z));
    }

    #[test]
    fn the_lamp_under_the_pointer_has_the_angles_it_was_drawn_at() {
        let camera = Camera::default();
        let aspect = 2.0;
        for (theta, phi) in [(75.0f64, 0.0f64), (30.0, 200.0), (60.0, 300.0)] {
            let lamp = crate::trace::direction(theta.to_radians(), phi.to_radians()) * 3.0;
            let ndc = camera.project(aspect, lamp.as_vec3()).unwrap();
            let (t, p) = lamp_angles_at(&camera, aspect, ndc, 3.0, lamp.as_vec3()).unwrap();
            assert!((t - theta).abs() < 0.05, "{t} vs {theta}");
            let dp = (p - phi).rem_euclid(360.0);
            assert!(dp.min(360.0 - dp) < 0.05, "{p} vs {phi}");
            assert!((-180.0..=180.0).contains(&p), "{p}");
            // Dragged in its plane of incidence, the lamp keeps its azimuth and finds its θ.
            let in_plane = lamp_theta_in_plane_at(&camera, aspect, ndc, phi).unwrap();
            assert!((in_plane - theta).abs() < 0.05, "{in_plane} vs {theta}");
        }
        // A pointer off the lamp's sphere still gives a θ in the plane of incidence, and moving
        // it up the screen raises the lamp towards the normal.
        let low = camera
            .project(aspect, crate::trace::direction(1.3, 0.0).as_vec3() * 3.0)
            .unwrap();
        let high = camera
            .project(aspect, crate::trace::direction(0.4, 0.0).as_vec3() * 3.0)
            .unwrap();
        let t_low = lamp_theta_in_plane_at(&camera, aspect, low, 0.0).unwrap();
        let t_high = lamp_theta_in_plane_at(&camera, aspect, high, 0.0).unwrap();
        assert!(t_high < t_low, "{t_high} vs {t_low}");
        assert_eq!(wrap_azimuth(350.0), -10.0);
        assert_eq!(wrap_azimuth(-180.0), 180.0);
        assert_eq!(wrap_azimuth(540.0), 180.0);
        // Far off the sphere: clamps to a valid lamp position.
        let (t, _) = lamp_angles_at(
            &camera,
            aspect,
            [0.99, -0.99],
            3.0,
            Vec3::new(3.0, 0.0, 0.5),
        )
        .unwrap();
        assert!((0.0..=89.9).contains(&t));
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(200.0, 100.0));
        let p = from_ndc(rect, [0.5, -0.5]);
        let back = to_ndc(rect, p);
        assert!((back[0] - 0.5).abs() < 1e-6 && (back[1] + 0.5).abs() < 1e-6);
    }

    #[test]
    fn framing_keeps_every_point_in_view_and_comes_as_close_as_it_can() {
        // A lamp nearly overhead (ISO 20 deg) and one near grazing, 3 units out, and the map.
        let points: Vec<Vec3> = [20f32, 85.0]
            .iter()
            .flat_map(|theta| {
                let t = theta.to_radians();
                [
                    Vec3::new(-3.0 * t.sin(), 0.0, 3.0 * t.cos()),
                    Vec3::new(3.0 * t.sin(), 0.0, 3.0 * t.cos()),
                ]
            })
            .chain([Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, -1.0, 0.0)])
            .collect();
        let start = Camera {
            distance: 2.0,
            pan: [0.7, -0.3],
            ..Camera::default()
        };
        let framed = start.framing(1.6, &points, 0.9);
        assert_eq!(framed.pan, [0.0, 0.0]);
        assert_eq!((framed.yaw, framed.pitch), (start.yaw, start.pitch));
        let inside = |camera: &Camera| {
            points.iter().all(|p| {
                camera
                    .project(1.6, *p)
                    .is_some_and(|[x, y]| x.abs() <= 0.9 && y.abs() <= 0.9)
            })
        };
        assert!(inside(&framed));
        let closer = Camera {
            distance: framed.distance * 0.97,
            ..framed
        };
        assert!(!inside(&closer), "no nearer camera shows them all");
    }
}
