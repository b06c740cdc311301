use super::*;

/// The scalar slab test the 4-wide one must agree with lane by lane.
fn slab(r: &PreparedRay, b: &Aabb, t_max: f32) -> Option<f32> {
    let b = [b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z];
    let (mut t0, mut t1) = (0.0f32, t_max);
    for a in 0..3 {
        let tn = (b[r.near[a] as usize] - r.org[a]) * r.inv[a];
        let tf = (b[r.far[a] as usize] - r.org[a]) * r.inv_far[a];
        t0 = if tn > t0 { tn } else { t0 };
        t1 = if tf < t1 { tf } else { t1 };
    }
    (t0 <= t1).then_some(t0)
}

struct Lcg(u64);
impl Lcg {
    fn f(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Closest and any-hit traversal over boxes-as-primitives equal brute force, for many
/// tree sizes (one leaf, a root of leaves, deep trees), including axis-parallel rays and
/// rays starting inside boxes.
#[test]
fn traversal_matches_brute_force() {
    let mut g = Lcg(7);
    for n in [1usize, 2, 3, 4, 5, 9, 17, 64, 300] {
        let boxes: Vec<Aabb> = (0..n)
            .map(|_| {
                let c = Vec3::new(g.f(), g.f(), g.f()) * 20.0 - 10.0;
                let e = Vec3::new(g.f(), g.f(), g.f()) * 2.0;
                Aabb::new(c - e, c + e)
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        assert_eq!(bvh.len(), n);
        for k in 0..2000 {
            let o = Vec3::new(g.f(), g.f(), g.f()) * 30.0 - 15.0;
            let mut d = Vec3::new(g.f(), g.f(), g.f()) * 2.0 - 1.0;
            if k % 7 == 0 {
                d.x = 0.0;
            }
            if k % 11 == 0 {
                d.y = -0.0;
            }
            let ray = Ray::new(o, d);
            let r = PreparedRay::new(&ray);
            let t_max = 5.0 + 40.0 * g.f();
            let brute = boxes
                .iter()
                .enumerate()
                .filter_map(|(i, b)| slab(&r, b, t_max).map(|t| (t, i as u32)))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let got = bvh.traverse(&ray, t_max, |p, limit| {
                slab(&r, &boxes[p as usize], limit).filter(|&t| {
                    // Ties go to the lower index, as brute force's order does.
                    t < limit || p < u32::MAX
                })
            });
            assert_eq!(
                got.map(|g| g.1),
                brute.map(|b| b.0),
                "n {n} ray {k}: closest distance"
            );
            let any = bvh.traverse_any(&ray, t_max, |p, _| {
                slab(&r, &boxes[p as usize], t_max).is_some()
            });
            assert_eq!(any, brute.is_some(), "n {n} ray {k}: any hit");
        }
        let st = bvh.stats();
        assert_eq!(
            st.leaf_size_histogram
                .iter()
                .enumerate()
                .map(|(k, c)| k * c)
                .sum::<usize>(),
            n
        );
    }
}

/// A grouped build keeps every primitive once and each leaf as runs of distinct groups in
/// ascending order, and its group traversal finds the brute-force closest hit.
#[test]
fn grouped_leaves_are_runs_of_one_group_and_traverse_like_brute_force() {
    let mut g = Lcg(11);
    for n in [1usize, 3, 4, 7, 40, 500] {
        let boxes: Vec<Aabb> = (0..n)
            .map(|_| {
                let c = Vec3::new(g.f(), g.f(), g.f()) * 20.0 - 10.0;
                let e = Vec3::new(g.f(), g.f(), g.f()) * 3.0;
                Aabb::new(c - e, c + e)
            })
            .collect();
        let group = |i: u32| (i * 7 + 3) % 3;
        let bvh = Bvh::build_grouped(&boxes, group);
        let mut seen = bvh.order().to_vec();
        seen.sort_unstable();
        assert_eq!(
            seen,
            (0..n as u32).collect::<Vec<_>>(),
            "n {n}: each primitive once"
        );
        let mut leaf_groups = Vec::new();
        for (k, run) in bvh.runs.iter().enumerate() {
            let gr = run.group & !LAST_RUN;
            assert!(run.first < run.end, "n {n}: empty run");
            assert!(
                bvh.order[run.positions()].iter().all(|&p| group(p) == gr),
                "n {n} run {k}: one group"
            );
            if let Some(&prev) = leaf_groups.last() {
                assert!(prev < gr, "n {n} run {k}: one run per group, ascending");
            }
            leaf_groups.push(gr);
            if run.group & LAST_RUN != 0 {
                leaf_groups.clear();
            }
        }
        assert!(leaf_groups.is_empty(), "n {n}: the last run ends its leaf");
        let mut runs = 0;
        for k in 0..500 {
            let o = Vec3::new(g.f(), g.f(), g.f()) * 30.0 - 15.0;
            let d = Vec3::new(g.f(), g.f(), g.f()) * 2.0 - 1.0;
            let ray = Ray::new(o, d);
            let r = PreparedRay::new(&ray);
            let t_max = 5.0 + 40.0 * g.f();
            let brute = boxes
                .iter()
                .filter_map(|b| slab(&r, b, t_max))
                .min_by(f32::total_cmp);
            let got = bvh.traverse_groups(&ray, t_max, |gr, run, limit| {
                runs += 1;
                let mut best: Option<f32> = None;
                for &p in &bvh.order()[run] {
                    assert_eq!(group(p), gr, "n {n} ray {k}: the run's group");
                    if let Some(t) = slab(&r, &boxes[p as usize], best.unwrap_or(limit)) {
                        best = Some(t);
                    }
                }
                best
            });
            assert_eq!(got, brute, "n {n} ray {k}: closest distance");
            let any = bvh.traverse_groups_any(&ray, t_max, |_, run, _| {
                bvh.order()[run]
                    .iter()
                    .any(|&p| slab(&r, &boxes[p as usize], t_max).is_some())
            });
            assert_eq!(any, brute.is_some(), "n {n} ray {k}: any hit");
        }
        assert!(runs > 0, "n {n}: some run reached");
    }
}
