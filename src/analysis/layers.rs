//! Cell layers, the reference's rule (`graph_from_image(..., ignore_cells_at_stack_margins
//! =True)`): cells at the stack margins are ignored; L1 = the other cells touching the
//! background; L2 = the other non-L1 cells with a wall to an L1 cell; everything else 0.

use super::{CellStats, Wall};

/// Sets `layer` on `cells` (sorted by label) from `walls` (sorted label pairs).
pub(crate) fn assign_layers(cells: &mut [CellStats], walls: &[Wall], background: u32) {
    let index =
        |cells: &[CellStats], label: u32| cells.binary_search_by_key(&label, |c| c.label).ok();
    for cell in cells.iter_mut() {
        cell.layer = 0;
    }
    for wall in walls {
        let [a, b] = wall.labels;
        let other = match (a == background, b == background) {
            (true, false) => b,
            (false, true) => a,
            _ => continue,
        };
        if let Some(i) = index(cells, other) {
            if !cells[i].at_margin {
                cells[i].layer = 1;
            }
        }
    }
    for wall in walls {
        let [a, b] = wall.labels;
        let (Some(ia), Some(ib)) = (index(cells, a), index(cells, b)) else {
            continue;
        };
        for (l1, other) in [(ia, ib), (ib, ia)] {
            let candidate = &cells[other];
            if cells[l1].layer == 1 && candidate.layer != 1 && !candidate.at_margin {
                cells[other].layer = 2;
            }
        }
    }
}
