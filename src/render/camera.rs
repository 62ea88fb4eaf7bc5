//! An orbiting camera that projects the 3D skeleton onto a 2D view.

use glam::Vec3;

/// Looks at `target` from `distance` metres away, `yaw` radians around the
/// vertical axis (0 looks at the body's front, from +Z) and `pitch` radians
/// above the horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub target: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
    /// Vertical field of view, radians.
    pub fov: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            target: Vec3::new(0.0, 0.9, 0.0),
            yaw: 0.5,
            pitch: 0.25,
            distance: 4.0,
            fov: 0.8,
        }
    }
}

/// A projected point: `x` to the right and `y` up in [-1, 1] across the
/// view's height (so `x` spans `aspect` times as much), `depth` in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projected {
    pub x: f32,
    pub y: f32,
    pub depth: f32,
}

impl Camera {
    pub fn eye(&self) -> Vec3 {
        let dir = Vec3::new(
            self.yaw.sin() * self.pitch.cos(),
            self.pitch.sin(),
            self.yaw.cos() * self.pitch.cos(),
        );
        self.target + dir * self.distance
    }

    /// Perspective projection; `None` for points behind the camera.
    pub fn project(&self, p: Vec3) -> Option<Projected> {
        let eye = self.eye();
        let forward = (self.target - eye).normalize_or(Vec3::NEG_Z);
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(forward);
        let rel = p - eye;
        let depth = rel.dot(forward);
        if depth <= 0.05 {
            return None;
        }
        let scale = 1.0 / (depth * (self.fov * 0.5).tan());
        Some(Projected {
            x: rel.dot(right) * scale,
            y: rel.dot(up) * scale,
            depth,
        })
    }

    pub fn orbit(&mut self, radians: f32) {
        self.yaw = (self.yaw + radians).rem_euclid(std::f32::consts::TAU);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn target_projects_to_the_centre_and_up_is_up() {
        let cam = Camera::default();
        let c = cam.project(cam.target).expect("in front");
        assert!(c.x.abs() < 1e-5 && c.y.abs() < 1e-5);
        let above = cam.project(cam.target + Vec3::Y).expect("in front");
        assert!(above.y > 0.1);
        assert!(
            cam.project(cam.eye() * 2.0 - cam.target).is_none(),
            "behind"
        );
    }
}
