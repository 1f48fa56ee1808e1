//! The body tree of a loaded model, by body id (0 is the world).

use mujoco_rs::prelude::*;
use std::ops::Range;

pub(super) struct Tree<'m> {
    pub model: &'m MjModel,
}

impl Tree<'_> {
    /// Every body but the world.
    pub fn bodies(&self) -> Range<usize> {
        1..self.model.nbody() as usize
    }

    pub fn name(&self, b: usize) -> String {
        self.model
            .id_to_name(MjtObjBase::mjOBJ_BODY, b)
            .unwrap_or_default()
            .to_string()
    }

    pub fn parent(&self, b: usize) -> usize {
        self.model.body_parentid()[b] as usize
    }

    pub fn children(&self, b: usize) -> Vec<usize> {
        self.bodies().filter(|&c| self.parent(c) == b).collect()
    }

    pub fn geoms(&self, b: usize) -> Range<usize> {
        let a = self.model.body_geomadr()[b].max(0) as usize;
        a..a + self.model.body_geomnum()[b] as usize
    }

    pub fn joints(&self, b: usize) -> Range<usize> {
        let a = self.model.body_jntadr()[b].max(0) as usize;
        a..a + self.model.body_jntnum()[b] as usize
    }

    /// Whether `b` is `ancestor` or lies below it.
    pub fn is_below(&self, mut b: usize, ancestor: usize) -> bool {
        while b != 0 {
            if b == ancestor {
                return true;
            }
            b = self.parent(b);
        }
        false
    }
}
