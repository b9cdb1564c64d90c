//! Reading the CSV files a run writes (`history.csv`, `events.csv`): the named columns of
//! every row, with errors that name the file, the line and the field.

/// The fields of the columns `want` (found by header name, in that order) of every row of
/// the CSV `text`, each with its line number. `file` names the file in errors.
pub fn columns<'t>(
    file: &str,
    text: &'t str,
    want: &[&str],
) -> Result<Vec<(usize, Vec<&'t str>)>, String> {
    let mut lines = text.lines();
    let head: Vec<&str> = lines
        .next()
        .ok_or(format!("{file}: empty"))?
        .trim_end()
        .split(',')
        .collect();
    let at = want
        .iter()
        .map(|w| {
            head.iter()
                .position(|n| n == w)
                .ok_or_else(|| format!("{file}: no column `{w}` in its header"))
        })
        .collect::<Result<Vec<usize>, String>>()?;
    lines
        .enumerate()
        .map(|(i, l)| {
            let f: Vec<&str> = l.trim_end().split(',').collect();
            at.iter()
                .map(|&c| f.get(c).copied())
                .collect::<Option<Vec<&str>>>()
                .map(|v| (i + 2, v))
                .ok_or_else(|| format!("{file}:{}: too few fields", i + 2))
        })
        .collect()
}

/// The finite number in field `v` of line `line` of `file`.
pub fn number(file: &str, line: usize, v: &str) -> Result<f64, String> {
    let x: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("{file}:{line}: `{v}` is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{file}:{line}: `{v}` is not finite"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_by_name_and_clear_errors() {
        let t = "a,b,c\n1,2,3\n4,5,6\n";
        let r = columns("f.csv", t, &["c", "a"]).unwrap();
        assert_eq!(r, vec![(2, vec!["3", "1"]), (3, vec!["6", "4"])]);
        assert!(columns("f.csv", t, &["d"])
            .unwrap_err()
            .contains("no column `d`"));
        assert!(columns("f.csv", "a,b\n1\n", &["b"])
            .unwrap_err()
            .contains("f.csv:2: too few fields"));
        assert!(columns("f.csv", "", &["a"]).unwrap_err().contains("empty"));
        assert_eq!(number("f.csv", 2, " 1.5 "), Ok(1.5));
        assert!(number("f.csv", 3, "x")
            .unwrap_err()
            .contains("f.csv:3: `x`"));
        assert!(number("f.csv", 3, "inf")
            .unwrap_err()
            .contains("not finite"));
    }
}
