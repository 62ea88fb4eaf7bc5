//! k-means over flat f32 vectors: k-means++ start, Lloyd iterations with a
//! parallel assignment step. Deterministic for a seed: every sum runs in point
//! order and ties go to the lower centroid index.

use crate::rng::Rng;
use rayon::prelude::*;

/// Clusters `points` (`n * dim`, row-major) into at most `k` groups and
/// returns their centroids (`k * dim`). With no more points than `k`, every
/// point is its own centroid.
pub(crate) fn kmeans(
    points: &[f32],
    dim: usize,
    k: usize,
    iterations: usize,
    seed: u64,
) -> Vec<f32> {
    let n = points.len() / dim;
    if n <= k {
        return points.to_vec();
    }
    let row = |i: usize| &points[i * dim..(i + 1) * dim];
    let mut centroids = plus_plus(points, dim, k, seed);
    let mut assignment = vec![usize::MAX; n];
    for _ in 0..iterations.max(1) {
        let nearest_now: Vec<(usize, f32)> = (0..n)
            .into_par_iter()
            .map(|i| nearest(row(i), &centroids, dim))
            .collect();
        let changed = nearest_now
            .iter()
            .zip(&assignment)
            .filter(|((c, _), a)| c != *a)
            .count();
        for (a, (c, _)) in assignment.iter_mut().zip(&nearest_now) {
            *a = *c;
        }
        update(points, dim, k, &assignment, &nearest_now, &mut centroids);
        // A few points changing sides no longer moves the centroids much.
        if changed * 1000 <= n {
            break;
        }
    }
    centroids
}

/// The index and squared distance of the centroid nearest to `x`.
pub(crate) fn nearest(x: &[f32], centroids: &[f32], dim: usize) -> (usize, f32) {
    let mut best = (0, f32::INFINITY);
    for (c, centroid) in centroids.chunks_exact(dim).enumerate() {
        if let Some(d) = distance_below(x, centroid, best.1) {
            best = (c, d);
        }
    }
    best
}

/// Squared distance, or `None` as soon as it reaches `bound`: most
/// centroids are far, so stopping early saves most of the work.
fn distance_below(a: &[f32], b: &[f32], bound: f32) -> Option<f32> {
    const BLOCK: usize = 64;
    let mut total = 0.0f32;
    for (ab, bb) in a.chunks(BLOCK).zip(b.chunks(BLOCK)) {
        total += squared_distance(ab, bb);
        if total >= bound {
            return None;
        }
    }
    Some(total)
}

/// Squared distance with eight running sums, which the compiler vectorises.
fn squared_distance(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ac, bc) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ac
        .remainder()
        .iter()
        .zip(bc.remainder())
        .map(|(x, y)| (x - y) * (x - y))
        .sum();
    for (x, y) in ac.zip(bc) {
        for l in 0..8 {
            let d = x[l] - y[l];
            acc[l] += d * d;
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// k-means++: each new centroid drawn with probability proportional to the
/// squared distance to the nearest centroid so far.
fn plus_plus(points: &[f32], dim: usize, k: usize, seed: u64) -> Vec<f32> {
    let n = points.len() / dim;
    let row = |i: usize| &points[i * dim..(i + 1) * dim];
    let mut rng = Rng::new(seed);
    let mut centroids = Vec::with_capacity(k * dim);
    centroids.extend_from_slice(row(rng.below(n)));
    let mut d2: Vec<f32> = (0..n)
        .into_par_iter()
        .map(|i| squared_distance(row(i), &centroids[..dim]))
        .collect();
    while centroids.len() < k * dim {
        let total: f64 = d2.iter().map(|&d| d as f64).sum();
        let pick = if total > 0.0 {
            let mut target = rng.next_f64() * total;
            let mut chosen = n - 1;
            for (i, &d) in d2.iter().enumerate() {
                target -= d as f64;
                if target < 0.0 {
                    chosen = i;
                    break;
                }
            }
            chosen
        } else {
            rng.below(n)
        };
        let start = centroids.len();
        centroids.extend_from_slice(row(pick));
        let newest = &centroids[start..];
        d2.par_iter_mut().enumerate().for_each(|(i, d)| {
            let nd = squared_distance(row(i), newest);
            if nd < *d {
                *d = nd;
            }
        });
    }
    centroids
}

/// Moves each centroid to the mean of its points. A centroid left with no
/// points takes the point farthest from its own centroid, so no entry of the
/// codebook goes unused.
fn update(
    points: &[f32],
    dim: usize,
    k: usize,
    assignment: &[usize],
    nearest: &[(usize, f32)],
    centroids: &mut [f32],
) {
    let mut sums = vec![0.0f64; k * dim];
    let mut counts = vec![0usize; k];
    for (i, &c) in assignment.iter().enumerate() {
        counts[c] += 1;
        let sum = &mut sums[c * dim..(c + 1) * dim];
        for (s, &x) in sum.iter_mut().zip(&points[i * dim..(i + 1) * dim]) {
            *s += x as f64;
        }
    }
    let mut farthest: Vec<usize> = (0..assignment.len()).collect();
    farthest.sort_by(|&a, &b| nearest[b].1.total_cmp(&nearest[a].1).then(a.cmp(&b)));
    let mut spare = farthest.into_iter();
    for c in 0..k {
        let centroid = &mut centroids[c * dim..(c + 1) * dim];
        if counts[c] == 0 {
            if let Some(p) = spare.next() {
                centroid.copy_from_slice(&points[p * dim..(p + 1) * dim]);
            }
            continue;
        }
        let inv = 1.0 / counts[c] as f64;
        for (x, s) in centroid.iter_mut().zip(&sums[c * dim..(c + 1) * dim]) {
            *x = (s * inv) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blobs(seed: u64) -> Vec<f32> {
        let mut rng = Rng::new(seed);
        let centres = [[0.0f32, 0.0], [10.0, 0.0], [0.0, 10.0]];
        (0..300)
            .flat_map(|i| {
                let c = centres[i % 3];
                [c[0] + 0.3 * rng.normal(), c[1] + 0.3 * rng.normal()]
            })
            .collect()
    }

    fn assign(points: &[f32], centroids: &[f32]) -> Vec<usize> {
        points
            .chunks_exact(2)
            .map(|x| nearest(x, centroids, 2).0)
            .collect()
    }

    #[test]
    fn finds_three_separate_blobs() {
        let points = blobs(1);
        let centroids = kmeans(&points, 2, 3, 50, 9);
        assert_eq!(centroids.len(), 6);
        let assignment = assign(&points, &centroids);
        // Points of one blob share a centroid and blobs do not share one.
        for i in 0..300 {
            assert_eq!(assignment[i], assignment[i % 3]);
        }
        let mut firsts: Vec<usize> = assignment[..3].to_vec();
        firsts.sort();
        firsts.dedup();
        assert_eq!(firsts.len(), 3);
    }

    #[test]
    fn same_seed_same_centroids() {
        let points = blobs(2);
        let a = kmeans(&points, 2, 7, 20, 5);
        let b = kmeans(&points, 2, 7, 20, 5);
        assert_eq!(a, b);
        assert_eq!(a.len(), 14);
    }

    #[test]
    fn few_points_are_their_own_centroids() {
        let points = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(kmeans(&points, 2, 5, 10, 0), points);
    }

    #[test]
    fn nearest_matches_brute_force() {
        let points = blobs(3);
        let centroids = &points[..20];
        for x in points.chunks_exact(2) {
            let (c, d) = nearest(x, centroids, 2);
            let brute = centroids
                .chunks_exact(2)
                .map(|cc| squared_distance(x, cc))
                .fold(f32::INFINITY, f32::min);
            assert!((d - brute).abs() < 1e-6, "centroid {c}");
        }
    }
}
