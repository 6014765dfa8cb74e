//! The best assignment of rows to distinct columns (the Hungarian method): the coupled
//! decision of an exclusive relation, where no two agents may name the same target (two
//! markers never mark one opponent). Exact, O(rows² · columns); a frame's problem is at most
//! 32 agents wide.

/// The columns, one per row and all distinct, that maximise the sum of `score(row, column)`
/// over `rows` rows and `columns ≥ rows` columns. A score of −∞ forbids the pair; the answer
/// may then use it only where no assignment avoids it.
pub fn best_assignment<'a>(
    rows: usize,
    columns: usize,
    score: &dyn Fn(usize, usize) -> f64,
    work: &'a mut Assignment,
) -> &'a [usize] {
    assert!(
        rows <= columns,
        "{rows} rows cannot take distinct columns of {columns}"
    );
    // Minimise cost = −score, with forbidden pairs at a cost above any allowed total.
    // The scores once, into the cost table the solver reads many times.
    let mut worst = 0f64;
    let mut table = std::mem::take(&mut work.cost);
    table.clear();
    for r in 0..rows {
        for c in 0..columns {
            let s = score(r, c);
            if s.is_finite() {
                worst = worst.max(s.abs());
            }
            table.push(s);
        }
    }
    let forbidden = 4.0 * (worst + 1.0) * (rows as f64 + 1.0);
    for s in &mut table {
        *s = if s.is_finite() { -*s } else { forbidden };
    }
    work.solve(rows, columns, &table);
    work.cost = table;
    &work.answer
}

/// The method's buffers, kept between frames (nothing allocated once they have grown).
#[derive(Debug, Clone, Default)]
pub struct Assignment {
    /// Potentials of the rows (1-based, 0 a sentinel) and of the columns.
    u: Vec<f64>,
    v: Vec<f64>,
    /// `owner[c]`: the row (1-based) holding column c, 0 for none.
    owner: Vec<usize>,
    way: Vec<usize>,
    slack: Vec<f64>,
    used: Vec<bool>,
    answer: Vec<usize>,
    /// cost[r·columns + c], the last problem's.
    cost: Vec<f64>,
}

impl Assignment {
    /// `cost[r·columns + c]`: the assignment of least total cost.
    fn solve(&mut self, rows: usize, columns: usize, cost: &[f64]) {
        let (n, m) = (rows, columns);
        for buf in [&mut self.u, &mut self.v, &mut self.slack] {
            buf.clear();
            buf.resize(m.max(n) + 1, 0.0);
        }
        self.owner.clear();
        self.owner.resize(m + 1, 0);
        self.way.clear();
        self.way.resize(m + 1, 0);
        // Each row in turn joins by the shortest augmenting path over reduced costs.
        for row in 1..=n {
            self.owner[0] = row;
            let mut c0 = 0;
            self.slack[..=m].fill(f64::INFINITY);
            self.used.clear();
            self.used.resize(m + 1, false);
            loop {
                self.used[c0] = true;
                let r0 = self.owner[c0];
                let (mut delta, mut c1) = (f64::INFINITY, 0);
                for c in 1..=m {
                    if self.used[c] {
                        continue;
                    }
                    let reduced = cost[(r0 - 1) * m + c - 1] - self.u[r0] - self.v[c];
                    if reduced < self.slack[c] {
                        self.slack[c] = reduced;
                        self.way[c] = c0;
                    }
                    if self.slack[c] < delta {
                        delta = self.slack[c];
                        c1 = c;
                    }
                }
                for c in 0..=m {
                    if self.used[c] {
                        self.u[self.owner[c]] += delta;
                        self.v[c] -= delta;
                    } else {
                        self.slack[c] -= delta;
                    }
                }
                c0 = c1;
                if self.owner[c0] == 0 {
                    break;
                }
            }
            // Flip the path's columns back to the root.
            while c0 != 0 {
                let c1 = self.way[c0];
                self.owner[c0] = self.owner[c1];
                c0 = c1;
            }
        }
        self.answer.clear();
        self.answer.resize(n, usize::MAX);
        for c in 1..=m {
            if self.owner[c] != 0 {
                self.answer[self.owner[c] - 1] = c - 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every injective choice of columns, by brute force.
    fn brute(rows: usize, columns: usize, score: &dyn Fn(usize, usize) -> f64) -> f64 {
        fn go(
            r: usize,
            rows: usize,
            used: &mut Vec<bool>,
            score: &dyn Fn(usize, usize) -> f64,
        ) -> f64 {
            if r == rows {
                return 0.0;
            }
            let mut best = f64::NEG_INFINITY;
            for c in 0..used.len() {
                if !used[c] {
                    used[c] = true;
                    best = best.max(score(r, c) + go(r + 1, rows, used, score));
                    used[c] = false;
                }
            }
            best
        }
        go(0, rows, &mut vec![false; columns], score)
    }

    #[test]
    fn the_assignment_is_the_best_of_every_injective_choice() {
        let mut work = Assignment::default();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for trial in 0..300 {
            let rows = 1 + trial % 5;
            let columns = rows + (trial / 5) % 4;
            let table: Vec<f64> = (0..rows * columns)
                .map(|_| {
                    let x = next();
                    // Ties and forbidden pairs now and then.
                    if x < 0.1 {
                        f64::NEG_INFINITY
                    } else {
                        (x * 8.0).round() - 4.0
                    }
                })
                .collect();
            let score = |r: usize, c: usize| table[r * columns + c];
            let answer = best_assignment(rows, columns, &score, &mut work).to_vec();
            let mut seen = vec![false; columns];
            for &c in &answer {
                assert!(
                    c < columns && !seen[c],
                    "trial {trial}: {answer:?} is not injective"
                );
                seen[c] = true;
            }
            let got: f64 = answer.iter().enumerate().map(|(r, &c)| score(r, c)).sum();
            let want = brute(rows, columns, &score);
            assert!(
                got == want || (got - want).abs() < 1e-9,
                "trial {trial}: {got} against the best {want} ({rows}×{columns}, {table:?})"
            );
        }
    }

    #[test]
    fn two_rows_that_want_one_column_split_by_what_the_second_choice_costs() {
        let mut work = Assignment::default();
        // Both want column 0; row 1 loses less by taking column 1.
        let table = [[5.0, 1.0], [4.0, 3.5]];
        let answer = best_assignment(2, 2, &|r, c| table[r][c], &mut work);
        assert_eq!(answer, &[0, 1]);
        let table = [[5.0, 4.9], [4.0, 0.0]];
        let answer = best_assignment(2, 2, &|r, c| table[r][c], &mut work);
        assert_eq!(answer, &[1, 0]);
    }
}
