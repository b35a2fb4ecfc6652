//! Closed sets by name: each set (solver methods, costs, built-in geometries, image planes)
//! lists its names once, as a `NAMES` table beside its enum, and is read here outside scene
//! files (the command line, Python), with the error listing the valid names.

/// The entry of `names` called `name` (a `-` read as `_`), else an error naming `what` and
/// listing the names: the one reading of a closed set's names outside scene files.
pub fn named<T: Copy>(names: &[(&str, T)], what: &str, name: &str) -> Result<T, String> {
    let wanted = name.replace('-', "_");
    names
        .iter()
        .find(|(n, _)| *n == wanted)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let all: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
            format!("{what} `{name}` is not one of {}", all.join(", "))
        })
}
