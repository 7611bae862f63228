//! Screen rectangles of world-space bounds: the scissors that keep a pass to
//! the pixels it can touch.

use ash::vk;
use glam::{Vec2, Vec3};

use super::portal;
use super::view::{VertexProgram, View};

/// Where `bounds` can appear in `view`, in normalized device coordinates
/// (x and y from -1 to 1; +y up): the smallest and largest corner of their
/// projected corners. None when the view is not linear or a corner lies at
/// or behind the eye, where the corners do not bound the projection.
pub fn ndc_rect(view: &View, bounds: (Vec3, Vec3)) -> Option<(Vec2, Vec2)> {
    if view.program != VertexProgram::Linear {
        return None;
    }
    let (lo, hi) = bounds;
    let (mut min, mut max) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let clip = view.clip_from_world * c.extend(1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let ndc = Vec2::new(clip.x, clip.y) / clip.w;
        min = min.min(ndc);
        max = max.max(ndc);
    }
    Some((min, max))
}

/// Pixels of `area` that `bounds` can cover in `view`, rounded outwards; None
/// when the view is not linear or a corner lies at or behind the eye.
pub fn screen_rect(view: &View, bounds: (Vec3, Vec3), area: vk::Rect2D) -> Option<vk::Rect2D> {
    let (min, max) = ndc_rect(view, bounds)?;
    // NDC y = +1 is the top row (the viewport's height is negative).
    let (w, h) = (area.extent.width as f32, area.extent.height as f32);
    let to_px = |x: f32, y: f32| ((x * 0.5 + 0.5) * w, (0.5 - y * 0.5) * h);
    let (x0, y1) = to_px(min.x, min.y);
    let (x1, y0) = to_px(max.x, max.y);
    // One pixel of margin against rounding in the projection.
    let clamp = |v: f32, size: f32| v.clamp(0.0, size) as i64;
    let (x0, x1) = (clamp(x0.floor() - 1.0, w), clamp(x1.ceil() + 1.0, w));
    let (y0, y1) = (clamp(y0.floor() - 1.0, h), clamp(y1.ceil() + 1.0, h));
    Some(vk::Rect2D {
        offset: vk::Offset2D {
            x: area.offset.x + x0 as i32,
            y: area.offset.y + y0 as i32,
        },
        extent: vk::Extent2D {
            width: (x1 - x0) as u32,
            height: (y1 - y0) as u32,
        },
    })
}

/// The overlap of two rectangles (empty, at `a`'s corner, when none).
pub fn intersect(a: vk::Rect2D, b: vk::Rect2D) -> vk::Rect2D {
    let x0 = a.offset.x.max(b.offset.x);
    let y0 = a.offset.y.max(b.offset.y);
    let x1 = (a.offset.x + a.extent.width as i32).min(b.offset.x + b.extent.width as i32);
    let y1 = (a.offset.y + a.extent.height as i32).min(b.offset.y + b.extent.height as i32);
    rect_between(x0, y0, x1, y1)
}

/// The rectangle from (x0, y0) to (x1, y1), empty where x1 < x0 or y1 < y0.
fn rect_between(x0: i32, y0: i32, x1: i32, y1: i32) -> vk::Rect2D {
    vk::Rect2D {
        offset: vk::Offset2D { x: x0, y: y0 },
        extent: vk::Extent2D {
            width: (x1 - x0).max(0) as u32,
            height: (y1 - y0).max(0) as u32,
        },
    }
}

/// The smallest rectangle holding both (either may be empty).
fn union(a: vk::Rect2D, b: vk::Rect2D) -> vk::Rect2D {
    let empty = |r: vk::Rect2D| r.extent.width == 0 || r.extent.height == 0;
    if empty(a) {
        return b;
    }
    if empty(b) {
        return a;
    }
    let x0 = a.offset.x.min(b.offset.x);
    let y0 = a.offset.y.min(b.offset.y);
    let x1 = (a.offset.x + a.extent.width as i32).max(b.offset.x + b.extent.width as i32);
    let y1 = (a.offset.y + a.extent.height as i32).max(b.offset.y + b.extent.height as i32);
    rect_between(x0, y0, x1, y1)
}

/// The pixels of `area` that objects of bounds `objects` can cover in the
/// linear `view`: the union of their screen rectangles, skipping those
/// wholly outside the view volume; all of `area` when one reaches behind
/// the eye or the view is not linear. Everything a frame draws in the
/// camera's view — each object, each portal's region (inside its object),
/// each technique's surface — lies in it.
pub fn drawn_rect(
    view: &View,
    objects: impl Iterator<Item = (Vec3, Vec3)>,
    area: vk::Rect2D,
) -> vk::Rect2D {
    let mut drawn = vk::Rect2D {
        offset: area.offset,
        extent: vk::Extent2D::default(),
    };
    for bounds in objects {
        if !portal::in_view(view.clip_from_world, bounds) {
            continue;
        }
        match screen_rect(view, bounds, area) {
            Some(r) => drawn = union(drawn, r),
            None => return area,
        }
    }
    drawn
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::view::VertexProgram;
    use crate::scene::Camera;

    fn area(w: u32, h: u32) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: vk::Extent2D {
                width: w,
                height: h,
            },
        }
    }

    fn camera() -> View {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 60.0,
            near: 0.1,
            far: 100.0,
        };
        View::camera(&camera, 2.0)
    }

    #[test]
    fn a_box_in_the_upper_right_gets_a_scissor_there_with_a_margin() {
        let bounds = (Vec3::new(1.0, 1.0, -0.1), Vec3::new(2.0, 2.0, 0.1));
        let r = screen_rect(&camera(), bounds, area(200, 100)).unwrap();
        // Upper right quarter, not touching the centre or the edges.
        assert!(r.offset.x > 100 && r.offset.y > 0, "{r:?}");
        assert!(r.offset.y + (r.extent.height as i32) < 50, "{r:?}");
        assert!(r.offset.x + (r.extent.width as i32) < 200, "{r:?}");
        // Every corner's pixel lies inside it.
        let v = camera();
        for c in [bounds.0, bounds.1, Vec3::new(1.0, 2.0, 0.1)] {
            let p = v.clip_from_world * c.extend(1.0);
            let (x, y) = (
                (p.x / p.w * 0.5 + 0.5) * 200.0,
                (0.5 - p.y / p.w * 0.5) * 100.0,
            );
            assert!(x >= r.offset.x as f32 && x <= (r.offset.x + r.extent.width as i32) as f32);
            assert!(y >= r.offset.y as f32 && y <= (r.offset.y + r.extent.height as i32) as f32);
        }
    }

    #[test]
    fn bounds_behind_the_eye_or_a_curved_view_leave_the_scissor_alone() {
        let behind = (Vec3::new(-1.0, -1.0, 4.0), Vec3::new(1.0, 1.0, 6.0));
        assert_eq!(screen_rect(&camera(), behind, area(200, 100)), None);
        let curved = View {
            program: VertexProgram::CurvedFacets,
            ..camera()
        };
        let ahead = (Vec3::splat(-0.1), Vec3::splat(0.1));
        assert_eq!(screen_rect(&curved, ahead, area(200, 100)), None);
    }

    #[test]
    fn rectangles_intersect_and_disjoint_ones_are_empty() {
        let a = area(100, 100);
        let b = vk::Rect2D {
            offset: vk::Offset2D { x: 50, y: 60 },
            extent: vk::Extent2D {
                width: 100,
                height: 10,
            },
        };
        let i = intersect(a, b);
        assert_eq!(
            (i.offset.x, i.offset.y, i.extent.width, i.extent.height),
            (50, 60, 50, 10)
        );
        let far = vk::Rect2D {
            offset: vk::Offset2D { x: 300, y: 0 },
            ..a
        };
        let e = intersect(a, far);
        assert_eq!((e.extent.width, e.extent.height), (0, 100));
    }

    #[test]
    fn what_is_drawn_is_the_union_of_the_objects_in_view() {
        let a = area(200, 100);
        let right = (Vec3::new(1.0, 1.0, -0.1), Vec3::new(2.0, 2.0, 0.1));
        let left = (Vec3::new(-2.0, -2.0, -0.1), Vec3::new(-1.0, -1.0, 0.1));
        let out_of_view = (Vec3::new(50.0, 0.0, -0.1), Vec3::new(51.0, 1.0, 0.1));
        let (r, l) = (
            screen_rect(&camera(), right, a).unwrap(),
            screen_rect(&camera(), left, a).unwrap(),
        );
        let u = drawn_rect(&camera(), [right, left, out_of_view].into_iter(), a);
        assert_eq!((u.offset.x, u.offset.y), (l.offset.x, r.offset.y));
        assert_eq!(
            u.offset.x + u.extent.width as i32,
            r.offset.x + r.extent.width as i32
        );
        assert_eq!(
            u.offset.y + u.extent.height as i32,
            l.offset.y + l.extent.height as i32
        );
        // Nothing in view: nothing drawn; anything behind the eye: everything.
        let none = drawn_rect(&camera(), [out_of_view].into_iter(), a);
        assert_eq!((none.extent.width, none.extent.height), (0, 0));
        let behind = (Vec3::new(-1.0, -1.0, 4.0), Vec3::new(1.0, 1.0, 6.0));
        assert_eq!(drawn_rect(&camera(), [right, behind].into_iter(), a), a);
    }
}
