//! Markdown tables as the tools print them: `| a | b |` rows under a `|---|---|` rule; an empty
//! cell is written `| |`.

use std::fmt::{Display, Write};

/// One table row of `cells`, without a line end.
pub fn row<I>(cells: I) -> String
where
    I: IntoIterator,
    I::Item: Display,
{
    let mut s = String::from("|");
    for c in cells {
        let len = s.len();
        let _ = write!(s, " {c}");
        if s.len() == len + 1 {
            s.truncate(len);
        }
        s.push_str(" |");
    }
    s
}

/// The header row of `cells` and the rule under it (`|---|` per column), without a line end
/// after the rule.
pub fn header<I>(cells: I) -> String
where
    I: IntoIterator,
    I::Item: Display,
{
    let mut n = 0;
    let head = row(cells.into_iter().inspect(|_| n += 1));
    format!("{head}\n|{}", "---|".repeat(n))
}

/// A table built row by row; [`Table::text`] ends every line with `\n`.
#[derive(Clone, Debug, Default)]
pub struct Table {
    text: String,
}

impl Table {
    /// A table with this header.
    pub fn new<I>(cells: I) -> Self
    where
        I: IntoIterator,
        I::Item: Display,
    {
        let mut text = header(cells);
        text.push('\n');
        Table { text }
    }

    /// Appends a row.
    pub fn row<I>(&mut self, cells: I) -> &mut Self
    where
        I: IntoIterator,
        I::Item: Display,
    {
        self.text.push_str(&row(cells));
        self.text.push('\n');
        self
    }

    /// The table's markdown, every line ended by `\n`.
    pub fn text(&self) -> &str {
        &self.text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_header_and_empty_cells() {
        assert_eq!(row(["a", "", "c"]), "| a | | c |");
        assert_eq!(header(["", "l1", "l2"]), "| | l1 | l2 |\n|---|---|---|");
        let mut t = Table::new(["x", "y"]);
        t.row([1.5, 2.0]).row(["-", "3"]);
        assert_eq!(t.text(), "| x | y |\n|---|---|\n| 1.5 | 2 |\n| - | 3 |\n");
    }
}
