use thiserror::Error;

/// Why a correction map cannot be built. Node numbers are 0-based indices into the map's
/// nodes (the mesh reader turns them into file lines).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum MapError {
    /// A sensor names a map the project does not have (validation refuses such projects).
    #[error("the project has no map of this name")]
    Missing,
    /// Fewer than three nodes.
    #[error("a correction map needs at least 3 nodes, this one has {have}")]
    TooFewNodes {
        /// Nodes given.
        have: usize,
    },
    /// All nodes lie on one line of the (azimuth, elevation) plane: nothing to interpolate in.
    #[error(
        "the mesh nodes' measured directions are collinear: they span no area to interpolate in"
    )]
    CollinearNodes,
    /// Two nodes were measured at the same direction but have different true directions.
    #[error(
        "nodes #{} and #{} were measured at the same direction but surveyed at different ones",
        .first + 1, .second + 1
    )]
    DuplicateNode {
        /// The first node.
        first: usize,
        /// The node contradicting it.
        second: usize,
    },
    /// A triangle's true directions run the other way round from its measured ones: the map
    /// folds over (is not monotonic) there, so a measured direction would have two corrections.
    #[error(
        "the map folds over between nodes #{}, #{} and #{}: their true directions are in the opposite order to the measured ones",
        .nodes[0] + 1, .nodes[1] + 1, .nodes[2] + 1
    )]
    Folds {
        /// The triangle's nodes.
        nodes: [usize; 3],
    },
    /// The triangulation did not cover the nodes' hull (numerical trouble; never seen).
    #[error("the mesh could not be triangulated: {0}")]
    Triangulation(String),
}
