//! A tidy layout of a tree of boxes of different widths (Reingold–Tilford):
//! one row per level, each parent centred over its first and last child,
//! and each subtree pushed right of its left siblings just far enough that
//! no two boxes of a row come closer than the gap.
//!
//! Subtrees are placed bottom-up by comparing *contours*, the left and
//! right edge of each row of a subtree. A contour is stored deepest row
//! first with one shared offset, so a parent adds its own row in O(1),
//! shifting a whole subtree is O(1), and merging two siblings costs the
//! height of the shorter: linear in all (the Reingold–Tilford bound). The
//! walks are loops over the prefix array, so no depth overflows the stack.

/// The left and right edges of each row of a subtree: row `r` below the
/// subtree's root is at index `len - 1 - r`, its edges `left[..] + shift`.
struct Contour {
    shift: f64,
    left: Vec<f64>,
    right: Vec<f64>,
}

impl Contour {
    fn leaf(width: f64) -> Contour {
        Contour {
            shift: 0.0,
            left: vec![-width / 2.0],
            right: vec![width / 2.0],
        }
    }

    fn rows(&self) -> usize {
        self.left.len()
    }

    fn left_at(&self, row: usize) -> f64 {
        self.left[self.rows() - 1 - row] + self.shift
    }

    fn right_at(&self, row: usize) -> f64 {
        self.right[self.rows() - 1 - row] + self.shift
    }

    /// How far right of `self` a subtree with contour `next` must start so
    /// that their rows keep `gap` apart.
    fn separation(&self, next: &Contour, gap: f64) -> f64 {
        (0..self.rows().min(next.rows()))
            .map(|row| self.right_at(row) - next.left_at(row) + gap)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The contour of `self` and `right`, a subtree placed to its right.
    fn merge(mut self, mut right: Contour) -> Contour {
        let common = self.rows().min(right.rows());
        if self.rows() >= right.rows() {
            for row in 0..common {
                let at = self.rows() - 1 - row;
                self.right[at] = right.right_at(row) - self.shift;
            }
            self
        } else {
            for row in 0..common {
                let at = right.rows() - 1 - row;
                right.left[at] = self.left_at(row) - right.shift;
            }
            right
        }
    }
}

/// Where the boxes of a tree go.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// The centre of each box, 0 at the left edge of the leftmost box.
    pub x: Vec<f64>,
    /// The row of each box, 0 for the root.
    pub row: Vec<usize>,
    /// The parent of each box, `None` for the root.
    pub parent: Vec<Option<usize>>,
    /// From the left edge of the leftmost box to the right edge of the rightmost.
    pub width: f64,
    /// Number of rows.
    pub rows: usize,
}

/// Lays out the tree whose boxes, in prefix order, have these widths and
/// numbers of children, keeping at least `gap` between boxes of a row.
///
/// # Panics
/// If the boxes are not one complete prefix expression (a programming error).
pub fn tidy(widths: &[f64], arities: &[usize], gap: f64) -> Placement {
    let n = widths.len();
    assert!(
        n > 0 && arities.len() == n,
        "one arity per box, at least one box"
    );
    // Each box's centre relative to its parent's, found bottom-up.
    let mut offset = vec![0.0; n];
    // Reading the prefix array backwards finishes the last child first:
    // the stack's top holds the first child of the node being placed.
    let mut stack: Vec<(usize, Contour)> = Vec::new();
    for i in (0..n).rev() {
        let width = widths[i];
        if arities[i] == 0 {
            stack.push((i, Contour::leaf(width)));
            continue;
        }
        let (first, mut merged) = stack.pop().expect("complete prefix expression");
        // Children's centres in the frame where the first child's is 0.
        let mut placed = vec![(first, 0.0)];
        for _ in 1..arities[i] {
            let (child, mut contour) = stack.pop().expect("complete prefix expression");
            let at = merged.separation(&contour, gap);
            contour.shift += at;
            placed.push((child, at));
            merged = merged.merge(contour);
        }
        let middle = (placed[0].1 + placed[placed.len() - 1].1) / 2.0;
        for (child, at) in placed {
            offset[child] = at - middle;
        }
        merged.shift -= middle;
        merged.left.push(-width / 2.0 - merged.shift);
        merged.right.push(width / 2.0 - merged.shift);
        stack.push((i, merged));
    }
    // Top-down: absolute centres and rows from each parent's.
    let parent = parents(arities);
    let mut x = vec![0.0; n];
    let mut row = vec![0; n];
    for i in 1..n {
        let p = parent[i].expect("every box but the root has a parent");
        x[i] = x[p] + offset[i];
        row[i] = row[p] + 1;
    }
    let left = (0..n)
        .map(|i| x[i] - widths[i] / 2.0)
        .fold(f64::INFINITY, f64::min);
    let right = (0..n)
        .map(|i| x[i] + widths[i] / 2.0)
        .fold(f64::NEG_INFINITY, f64::max);
    x.iter_mut().for_each(|v| *v -= left);
    let rows = row.iter().max().map_or(1, |r| r + 1);
    Placement {
        x,
        row,
        parent,
        width: right - left,
        rows,
    }
}

/// The parent of each node of a complete prefix expression given by its
/// nodes' numbers of children (`None` for the root).
pub fn parents(arities: &[usize]) -> Vec<Option<usize>> {
    let mut parent = Vec::with_capacity(arities.len());
    // Open nodes and how many of their children are still to come.
    let mut open: Vec<(usize, usize)> = Vec::new();
    for (i, &arity) in arities.iter().enumerate() {
        parent.push(open.last().map(|&(p, _)| p));
        if let Some(top) = open.last_mut() {
            top.1 -= 1;
        }
        while matches!(open.last(), Some((_, 0))) {
            open.pop();
        }
        if arity > 0 {
            open.push((i, arity));
        }
    }
    parent
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random complete prefix expression of `n` or a few more boxes with
    /// 0–3 children and widths 10–60 (a small xorshift, fixed seed).
    fn random_tree(n: usize, seed: u64) -> (Vec<f64>, Vec<usize>) {
        let mut state = seed;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut widths, mut arities) = (Vec::new(), Vec::new());
        let mut open = 1usize;
        while open > 0 {
            let arity = if widths.len() + open >= n {
                0
            } else {
                (next() % 4) as usize
            };
            widths.push(10.0 + (next() % 51) as f64);
            arities.push(arity);
            open = open - 1 + arity;
        }
        (widths, arities)
    }

    #[test]
    fn no_two_boxes_of_a_row_overlap_and_parents_are_centred() {
        for seed in 1..40 {
            let (widths, arities) = random_tree(200, seed);
            let gap = 4.0;
            let p = tidy(&widths, &arities, gap);
            for r in 0..p.rows {
                let mut row: Vec<usize> = (0..widths.len()).filter(|&i| p.row[i] == r).collect();
                row.sort_by(|&a, &b| p.x[a].total_cmp(&p.x[b]));
                for pair in row.windows(2) {
                    let (a, b) = (pair[0], pair[1]);
                    let space = (p.x[b] - widths[b] / 2.0) - (p.x[a] + widths[a] / 2.0);
                    assert!(
                        space >= gap - 1e-9,
                        "seed {seed}: boxes {a} and {b} overlap"
                    );
                }
            }
            for (i, &arity) in arities.iter().enumerate() {
                let kids: Vec<usize> = (0..widths.len())
                    .filter(|&k| p.parent[k] == Some(i))
                    .collect();
                assert_eq!(kids.len(), arity);
                if let (Some(&first), Some(&last)) = (kids.first(), kids.last()) {
                    assert!((p.x[i] - (p.x[first] + p.x[last]) / 2.0).abs() < 1e-9);
                    assert!(kids.iter().all(|&k| p.row[k] == p.row[i] + 1));
                    assert!(kids.windows(2).all(|k| p.x[k[0]] < p.x[k[1]]));
                }
            }
            let left = (0..widths.len())
                .map(|i| p.x[i] - widths[i] / 2.0)
                .fold(f64::INFINITY, f64::min);
            assert!(left.abs() < 1e-9);
        }
    }

    #[test]
    fn a_binary_tree_packs_its_leaves_left_to_right() {
        // (+ R P): the leaves 10 wide, 2 apart, the root above their middle.
        let p = tidy(&[10.0, 10.0, 10.0], &[2, 0, 0], 2.0);
        assert_eq!(p.x, vec![11.0, 5.0, 17.0]);
        assert_eq!(p.row, vec![0, 1, 1]);
        assert_eq!(p.parent, vec![None, Some(0), Some(0)]);
        assert_eq!((p.width, p.rows), (22.0, 2));
    }

    #[test]
    fn a_million_rows_lay_out_without_recursion() {
        let n = 1_000_001;
        let mut arities = vec![1; n];
        arities[n - 1] = 0;
        let p = tidy(&vec![20.0; n], &arities, 5.0);
        assert_eq!(p.rows, n);
        assert_eq!(p.width, 20.0);
    }
}
