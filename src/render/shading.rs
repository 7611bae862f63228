//! Shading variants: which terms of the local shading equation a material
//! has, so that its draws run a fragment shader without the others.
//!
//! llvmpipe runs both sides of a branch, masking lanes, so a fragment shader
//! that tests "has a texture" or "has a highlight" per draw still pays for
//! the texture lookup and the specular `pow` on every fragment of every
//! material. The scene pipelines of linear views are therefore specialized
//! per combination the scene's materials use (`TEXTURED` and `SPECULAR` in
//! `shaders/include/shading.glsl`); leaving out a term whose factor is zero
//! (no texture: a factor of one; `specular` black: a term of zero) gives the
//! same bits (docs/performance.md, 18).

use crate::scene::Material;

/// The terms a material's local shading has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shading {
    /// A texture multiplies the diffuse colour.
    pub textured: bool,
    /// A specular highlight (`specular` not black).
    pub specular: bool,
}

impl Shading {
    /// Every term: what a pipeline without variants runs.
    pub const ALL: Shading = Shading {
        textured: true,
        specular: true,
    };

    /// How many variants there are.
    pub const COUNT: usize = 4;

    /// The terms `material` has.
    pub fn of(material: &Material) -> Shading {
        Shading {
            textured: material.texture.is_some(),
            specular: material.specular != glam::Vec3::ZERO,
        }
    }

    /// This variant's index in `0..COUNT`.
    pub fn index(self) -> usize {
        usize::from(self.textured) | usize::from(self.specular) << 1
    }

    /// The variant of index `index`.
    pub fn from_index(index: usize) -> Shading {
        Shading {
            textured: index & 1 != 0,
            specular: index & 2 != 0,
        }
    }

    /// Specialization constants 1 and 2 of the shading shaders.
    pub fn constants(self) -> [u32; 2] {
        [u32::from(self.textured), u32::from(self.specular)]
    }
}

/// The variants among `shadings` (each material's), by index (true where used).
pub fn used(shadings: &[Shading]) -> [bool; Shading::COUNT] {
    let mut used = [false; Shading::COUNT];
    for s in shadings {
        used[s.index()] = true;
    }
    used
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_round_trip_and_materials_map_to_their_terms() {
        for i in 0..Shading::COUNT {
            assert_eq!(Shading::from_index(i).index(), i);
        }
        assert_eq!(Shading::ALL.index(), Shading::COUNT - 1);
        let plain = Material::default();
        assert_eq!(
            Shading::of(&plain),
            Shading {
                textured: false,
                specular: false
            }
        );
        let shiny = Material {
            specular: glam::Vec3::new(0.0, 0.1, 0.0),
            texture: Some(0),
            ..Material::default()
        };
        assert_eq!(Shading::of(&shiny), Shading::ALL);
    }
}
