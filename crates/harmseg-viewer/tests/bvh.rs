//! Picking: the BVH hits the same triangle as a brute-force ray cast, and fast.

use harmseg_viewer::bvh::{brute_force, Bvh, Ray};
use harmseg_viewer::sample;
use std::time::Instant;

/// xorshift64*: deterministic random numbers without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32) / (1u64 << 24) as f32
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
    fn unit(&mut self) -> [f32; 3] {
        loop {
            let v = [self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0)];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n > 0.1 && n <= 1.0 {
                return v.map(|c| c / n);
            }
        }
    }
}

fn random_rays(rng: &mut Rng, n: usize, radius: f32) -> Vec<Ray> {
    (0..n)
        .map(|i| {
            let o = rng.unit().map(|c| c * radius * 1.5);
            if i % 4 == 3 {
                // Any direction (many miss).
                Ray { origin: o, dir: rng.unit() }
            } else {
                // Towards a random point inside the model's box (most hit).
                let t = [rng.range(-1.2, 1.2), rng.range(-1.6, 2.1), rng.range(-0.6, 0.6)];
                let d = [t[0] - o[0], t[1] - o[1], t[2] - o[2]];
                let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                Ray { origin: o, dir: d.map(|c| c / l) }
            }
        })
        .collect()
}

#[test]
fn bvh_matches_brute_force_on_1000_random_rays() {
    let m = sample::teddy();
    let bvh = Bvh::new(m.vertices(), m.faces());
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let rays = random_rays(&mut rng, 1000, 2.3);
    let mut hits = 0;
    for (i, r) in rays.iter().enumerate() {
        let a = bvh.cast(r);
        let b = brute_force(bvh.triangles(), r, &|_| false);
        assert_eq!(a.map(|h| h.face), b.map(|h| h.face), "ray {i}: {r:?}");
        if let (Some(a), Some(b)) = (a, b) {
            assert_eq!(a.t, b.t, "ray {i}");
            hits += 1;
        }
    }
    assert!(hits > 400, "only {hits} of 1000 rays hit the teddy");
    // Rays from inside hit the surface too, and filtered casts agree as well.
    for i in 0..200 {
        let r = Ray { origin: [0.0, 0.0, 0.0], dir: rng.unit() };
        let skip = |f: usize| f % 3 == i % 3;
        let a = bvh.cast_filtered(&r, &skip);
        let b = brute_force(bvh.triangles(), &r, &skip);
        assert_eq!(a.map(|h| h.face), b.map(|h| h.face), "inner ray {i}");
    }
}

/// A UV sphere of about `2 * n * n` triangles, as raw triangles.
fn sphere_triangles(n: usize) -> Vec<[[f32; 3]; 3]> {
    let p = |i: usize, j: usize| {
        let th = std::f32::consts::PI * i as f32 / n as f32;
        let ph = 2.0 * std::f32::consts::PI * j as f32 / n as f32;
        [th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()]
    };
    let mut t = Vec::with_capacity(2 * n * n);
    for i in 0..n {
        for j in 0..n {
            t.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
            t.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
        }
    }
    t
}

#[test]
fn a_pick_on_a_million_triangles_takes_under_a_millisecond() {
    let tris = sphere_triangles(708); // 1,002,528 triangles
    let t0 = Instant::now();
    let bvh = Bvh::from_triangles(tris);
    let build = t0.elapsed();
    let mut rng = Rng(42);
    let rays = random_rays(&mut rng, 1000, 1.0);
    let mut times = Vec::with_capacity(rays.len());
    let mut hits = 0;
    for r in &rays {
        let t = Instant::now();
        hits += bvh.cast(r).is_some() as usize;
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    let p99 = times[times.len() * 99 / 100];
    println!(
        "{} triangles: BVH built in {:.2} s; pick median {:.1} us, p99 {:.1} us; {hits} hits",
        bvh.n_triangles(),
        build.as_secs_f64(),
        median * 1e6,
        p99 * 1e6
    );
    // Cross-check a few against brute force.
    for r in rays.iter().take(20) {
        assert_eq!(bvh.cast(r).map(|h| h.face), brute_force(bvh.triangles(), r, &|_| false).map(|h| h.face));
    }
    if !cfg!(debug_assertions) {
        assert!(p99 < 1e-3, "p99 pick time {:.3} ms", p99 * 1e3);
    }
}
