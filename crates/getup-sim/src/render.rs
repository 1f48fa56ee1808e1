//! Off-screen rendering of a world (MuJoCo's renderer on EGL; works headless with Mesa).

use crate::world::World;
use mujoco_rs::prelude::*;
use mujoco_rs::renderer::MjRenderer;

/// An RGB frame, row-major, 3 bytes a pixel.
#[derive(Debug, Clone)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
}

/// Renders frames of one world with a camera that follows the robot's base.
pub struct Camera {
    renderer: MjRenderer,
    pub width: usize,
    pub height: usize,
}

impl Camera {
    /// `distance` 0 picks a distance from the robot's size.
    pub fn new(
        world: &World,
        width: usize,
        height: usize,
        distance: f64,
    ) -> Result<Camera, String> {
        let model = world.data().model();
        let mut renderer = MjRenderer::builder()
            .width(width as u32)
            .height(height as u32)
            .rgb(true)
            .depth(false)
            .build(model)
            .map_err(|e| format!("cannot start the off-screen renderer (EGL): {e}"))?;
        let mut cam = MjvCamera::new_tracking(world.robot.base_body);
        cam.distance = if distance > 0.0 {
            distance
        } else {
            4.0 * world.robot.spec.base.nominal_height.max(0.15)
        };
        cam.azimuth = 135.0;
        cam.elevation = -20.0;
        renderer.set_camera(cam);
        Ok(Camera {
            renderer,
            width,
            height,
        })
    }

    /// Stops following the robot and looks at a fixed point instead.
    pub fn look_at(&mut self, point: [f64; 3]) {
        let cam = self.renderer.camera_mut();
        cam.free();
        cam.lookat = point;
    }

    pub fn render(&mut self, world: &mut World) -> Result<Frame, String> {
        self.renderer
            .sync_data(world.data_mut())
            .map_err(|e| e.to_string())?;
        self.renderer.render().map_err(|e| e.to_string())?;
        let rgb = self
            .renderer
            .rgb_flat()
            .ok_or("renderer has no RGB buffer")?
            .to_vec();
        Ok(Frame {
            width: self.width,
            height: self.height,
            rgb,
        })
    }
}
