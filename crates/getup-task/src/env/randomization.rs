//! Domain randomisation: each episode's draw applied to the world before its start is placed.

use super::*;

impl FallRecovery {
    /// This episode's domain randomisation, if `TaskConfig::randomize` is on.
    pub fn randomization(&self) -> Option<&Draw> {
        self.draw.as_ref()
    }

    /// Makes this world the robot of `draw` (None: the nominal robot), before a start is placed.
    pub(super) fn apply_draw(&mut self, draw: Option<Draw>) {
        let n = self.world.robot.dof();
        match &draw {
            Some(d) => {
                self.world
                    .set_mass_properties(&d.mass_scale, d.base_com_offset);
                self.world
                    .set_motor_scales(&d.strength_scale, &d.kp_scale, &d.kd_scale);
                if let Some(mu) = d.friction {
                    self.world.set_friction(mu);
                }
            }
            None if self.draw.is_some() => {
                let ones = vec![1.0; self.world.robot.nbody()];
                self.world.set_mass_properties(&ones, [0.0; 3]);
                self.world
                    .set_motor_scales(&vec![1.0; n], &vec![1.0; n], &vec![1.0; n]);
                if self.draw.as_ref().is_some_and(|d| d.friction.is_some()) {
                    self.world.restore_friction();
                }
            }
            None => {}
        }
        self.draw = draw;
    }

    /// Draws this episode's robot from `seed` when randomisation is on.
    pub(super) fn randomize_for(&mut self, seed: u64) {
        let r = &self.cfg.randomize;
        if r.is_off() {
            return;
        }
        let draw = r.draw(
            seed,
            self.world.robot.nbody(),
            self.world.robot.dof(),
            self.cfg.episode_seconds,
            self.world.robot.total_mass,
        );
        self.noise_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x004E_015E);
        self.apply_draw(Some(draw));
    }
}
