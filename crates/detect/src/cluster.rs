//! Euclidean clustering (region growing with a radius) on a `kiddo` k-d tree.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// Neighbours each point's region grows through.
pub const NEIGHBOURS: usize = 6;

/// Labels `points` so that points closer than `radius_m` (directly or through a chain of such
/// points) share a label; labels are `0..count`, in order of first appearance. Each point's
/// region grows through at most its [`NEIGHBOURS`] nearest points within the radius, which keeps
/// the cost per point fixed on dense samples (a grid's nearest points are its immediate
/// neighbours, so chains along a sampled surface are kept).
///
/// ```
/// let points = [[0.0, 0.0, 1.0], [0.03, 0.0, 1.0], [0.06, 0.0, 1.0], [0.5, 0.0, 1.0]];
/// let (labels, count) = rung_detect::euclidean_clusters(&points, 0.04);
/// assert_eq!((labels, count), (vec![0, 0, 0, 1], 2));
/// ```
pub fn euclidean_clusters(points: &[[f32; 3]], radius_m: f64) -> (Vec<u32>, u32) {
    const UNSET: u32 = u32::MAX;
    let mut labels = vec![UNSET; points.len()];
    let Ok(tree) = ImmutableKdTree::<f32, 3>::new_from_slice(points) else {
        return (Vec::new(), 0);
    };
    let r2 = (radius_m * radius_m) as f32;
    let mut count = 0u32;
    let mut stack = Vec::new();
    for seed in 0..points.len() {
        if labels[seed] != UNSET {
            continue;
        }
        labels[seed] = count;
        stack.push(seed);
        while let Some(i) = stack.pop() {
            let k = NonZeroUsize::new(NEIGHBOURS).expect("non-zero");
            for found in tree.query(&points[i]).nearest_n::<SquaredEuclidean<f32>>(k).within(r2).unsorted().execute() {
                let j = found.item as usize;
                if labels[j] == UNSET {
                    labels[j] = count;
                    stack.push(j);
                }
            }
        }
        count += 1;
    }
    (labels, count)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Two lines of points farther apart than the radius are two clusters, whatever their
        /// position; points spaced below the radius along each line chain into one.
        #[test]
        fn separated_lines_are_separate_clusters(x in -1.0f32..1.0, y in -1.0f32..1.0, gap in 0.05f32..0.5, n in 2usize..40) {
            let mut points = Vec::new();
            for k in 0..n {
                points.push([x + 0.03 * k as f32, y, 1.5]);
            }
            for k in 0..n {
                points.push([x + 0.03 * k as f32, y + gap, 1.5]);
            }
            let (labels, count) = euclidean_clusters(&points, 0.04);
            prop_assert_eq!(count, 2);
            prop_assert!(labels[..n].iter().all(|&l| l == 0) && labels[n..].iter().all(|&l| l == 1));
        }
    }

    #[test]
    fn no_points_no_clusters() {
        assert_eq!(euclidean_clusters(&[], 0.04), (Vec::new(), 0));
    }
}
