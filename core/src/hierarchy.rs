//! Topology only: hierarchy nodes and the depth-ordered hierarchy that holds them.
//!
//! A node knows its name, its index and its parent's index, nothing of space or time
//! (the lab's decoupling). Parents always come before their children, so one pass from
//! index 0 upwards visits every parent before its children: forward kinematics relies on it.
//! Everything here is `const fn` where it can be, so a hierarchy can be built in a `static`.

use core::fmt;

/// Longest node name, in bytes (the lab's 32-byte buffer less its terminator).
pub const NAME_CAPACITY: usize = 31;

/// Position of a node in its hierarchy (and of its spatial pose in every hierarchical pose).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct NodeIndex(pub u16);

impl NodeIndex {
    /// The index as a `usize`, for indexing arrays.
    #[inline]
    pub const fn get(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for NodeIndex {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A fixed-capacity name of at most [`NAME_CAPACITY`] bytes of UTF-8.
///
/// Why not `heapless::String`: it has no safe `const` constructor from a `&str`, and the
/// built-in rigs must be buildable in `static`s on a microcontroller. This type is its
/// const-constructible equivalent (and converts to one with [`Name::to_heapless`]).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Name {
    bytes: [u8; NAME_CAPACITY],
    len: u8,
}

impl Name {
    /// The empty name.
    pub const EMPTY: Name = Name {
        bytes: [0; NAME_CAPACITY],
        len: 0,
    };

    /// Copies `s`; `None` when it is longer than [`NAME_CAPACITY`] bytes (never truncated,
    /// so a name is never cut inside a UTF-8 sequence).
    pub const fn new(s: &str) -> Option<Name> {
        let src = s.as_bytes();
        if src.len() > NAME_CAPACITY {
            return None;
        }
        let mut bytes = [0u8; NAME_CAPACITY];
        let mut i = 0;
        while i < src.len() {
            bytes[i] = src[i];
            i += 1;
        }
        Some(Name {
            bytes,
            len: src.len() as u8,
        })
    }

    /// The name as text.
    pub fn as_str(&self) -> &str {
        // Built only from `&str` and never truncated, so this is always valid UTF-8.
        core::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("")
    }

    /// Length in bytes.
    pub const fn len(&self) -> usize {
        self.len as usize
    }

    /// True for the empty name.
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Byte-wise equality usable in `const` contexts.
    pub const fn const_eq(&self, other: &Name) -> bool {
        if self.len != other.len {
            return false;
        }
        let mut i = 0;
        while i < self.len as usize {
            if self.bytes[i] != other.bytes[i] {
                return false;
            }
            i += 1;
        }
        true
    }

    /// Equality with a `&str`, usable in `const` contexts.
    pub const fn eq_str(&self, s: &str) -> bool {
        match Name::new(s) {
            Some(n) => self.const_eq(&n),
            None => false,
        }
    }

    /// The same text as a `heapless::String`.
    pub fn to_heapless(&self) -> heapless::String<NAME_CAPACITY> {
        let mut s = heapless::String::new();
        // Cannot fail: both hold NAME_CAPACITY bytes.
        let _ = s.push_str(self.as_str());
        s
    }
}

impl fmt::Debug for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One node of a hierarchy: topology only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HierarchyNode {
    /// The node's name, unique in its hierarchy.
    pub name: Name,
    /// Its own index in the hierarchy.
    pub index: NodeIndex,
    /// Its parent's index (always below `index`), or `None` for a root.
    pub parent: Option<NodeIndex>,
}

impl HierarchyNode {
    /// An unused slot: empty name, index 0, no parent.
    pub const EMPTY: HierarchyNode = HierarchyNode {
        name: Name::EMPTY,
        index: NodeIndex(0),
        parent: None,
    };

    /// A node with the given name, index and parent.
    pub const fn new(name: Name, index: NodeIndex, parent: Option<NodeIndex>) -> Self {
        HierarchyNode {
            name,
            index,
            parent,
        }
    }

    /// True for a root (no parent).
    pub const fn is_root(&self) -> bool {
        self.parent.is_none()
    }
}

/// A node as written by whoever builds a hierarchy: its name and its parent's index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeSpec<'a> {
    /// Node name (at most [`NAME_CAPACITY`] bytes, unique).
    pub name: &'a str,
    /// Parent index (must be below this node's own), or `None` for a root.
    pub parent: Option<u16>,
}

impl<'a> NodeSpec<'a> {
    /// A root node.
    pub const fn root(name: &'a str) -> Self {
        NodeSpec { name, parent: None }
    }

    /// A node under `parent`.
    pub const fn child(name: &'a str, parent: u16) -> Self {
        NodeSpec {
            name,
            parent: Some(parent),
        }
    }
}

/// Why a hierarchy could not be built. Each rule has its own variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum HierarchyError {
    /// More nodes than the hierarchy's capacity `N`.
    Capacity {
        /// The capacity that was exceeded.
        capacity: usize,
    },
    /// A node's name is longer than [`NAME_CAPACITY`] bytes.
    NameTooLong {
        /// Index of the offending node.
        node: u16,
        /// Its name's length in bytes.
        len: usize,
    },
    /// A node's name is empty.
    EmptyName {
        /// Index of the offending node.
        node: u16,
    },
    /// Two nodes share a name.
    DuplicateName {
        /// Index of the later node.
        node: u16,
        /// Index of the earlier node with the same name.
        first: u16,
    },
    /// A node's parent index is not below its own index (a parent after its child, a
    /// node its own parent, or a cycle).
    ParentNotBefore {
        /// Index of the offending node.
        node: u16,
        /// The parent index it named.
        parent: u16,
    },
}

impl fmt::Display for HierarchyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            HierarchyError::Capacity { capacity } => {
                write!(f, "more than {capacity} nodes (the hierarchy's capacity)")
            }
            HierarchyError::NameTooLong { node, len } => write!(
                f,
                "node {node}: name is {len} bytes, at most {NAME_CAPACITY} allowed"
            ),
            HierarchyError::EmptyName { node } => write!(f, "node {node}: name is empty"),
            HierarchyError::DuplicateName { node, first } => {
                write!(f, "node {node}: same name as node {first}")
            }
            HierarchyError::ParentNotBefore { node, parent } => write!(
                f,
                "node {node}: parent index {parent} is not below the node's own index \
                 (parents must come before their children)"
            ),
        }
    }
}

impl core::error::Error for HierarchyError {}

/// A tree of at most `N` nodes, stored flat in depth order (parents before children).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Hierarchy<const N: usize> {
    nodes: [HierarchyNode; N],
    /// Each node's parent index as a bare `u16`, [`Hierarchy::ROOT_SLOT`] for a root: the
    /// same topology as `nodes`, packed for the passes that walk it every frame (forward
    /// kinematics reads one 2-byte slot and makes one comparison, `parent < index`, where
    /// an `Option` inside a 38-byte node costs a load of its tag and a second branch).
    parents: [u16; N],
    count: usize,
}

impl<const N: usize> Default for Hierarchy<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Hierarchy<N> {
    /// Most nodes the hierarchy holds.
    pub const CAPACITY: usize = N;

    /// The parent slot of a root in [`Hierarchy::parent_slots`]: no node has this index
    /// (a hierarchy holds at most `u16::MAX` nodes, indices below it), so `slot < index`
    /// is false for a root and true for every other node.
    pub const ROOT_SLOT: u16 = u16::MAX;

    /// An empty hierarchy.
    pub const fn new() -> Self {
        Hierarchy {
            nodes: [HierarchyNode::EMPTY; N],
            parents: [Self::ROOT_SLOT; N],
            count: 0,
        }
    }

    /// Builds a hierarchy from node specs in depth order, validating every rule.
    /// Usable in `const` contexts, so built-in rigs can be `static`.
    pub const fn from_specs(specs: &[NodeSpec<'_>]) -> Result<Self, HierarchyError> {
        let mut h = Self::new();
        let mut i = 0;
        while i < specs.len() {
            if let Err(e) = h.push(specs[i].name, specs[i].parent) {
                return Err(e);
            }
            i += 1;
        }
        Ok(h)
    }

    /// Appends a node and returns its index, validating capacity, name and parent.
    pub const fn push(
        &mut self,
        name: &str,
        parent: Option<u16>,
    ) -> Result<NodeIndex, HierarchyError> {
        // Indices are u16 and the last one is the root slot, so a hierarchy ends below it
        // whatever its N.
        if self.count >= N || self.count >= Self::ROOT_SLOT as usize {
            return Err(HierarchyError::Capacity { capacity: N });
        }
        let index = self.count as u16;
        if name.is_empty() {
            return Err(HierarchyError::EmptyName { node: index });
        }
        let name = match Name::new(name) {
            Some(n) => n,
            None => {
                return Err(HierarchyError::NameTooLong {
                    node: index,
                    len: name.len(),
                })
            }
        };
        if let Some(p) = parent {
            if p >= index {
                return Err(HierarchyError::ParentNotBefore {
                    node: index,
                    parent: p,
                });
            }
        }
        let mut j = 0;
        while j < self.count {
            if self.nodes[j].name.const_eq(&name) {
                return Err(HierarchyError::DuplicateName {
                    node: index,
                    first: j as u16,
                });
            }
            j += 1;
        }
        self.parents[self.count] = match parent {
            Some(p) => p,
            None => Self::ROOT_SLOT,
        };
        let parent = match parent {
            Some(p) => Some(NodeIndex(p)),
            None => None,
        };
        self.nodes[self.count] = HierarchyNode::new(name, NodeIndex(index), parent);
        self.count += 1;
        Ok(NodeIndex(index))
    }

    /// Number of nodes.
    pub const fn count(&self) -> usize {
        self.count
    }

    /// True when there are no nodes.
    pub const fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The capacity `N`.
    pub const fn capacity(&self) -> usize {
        N
    }

    /// The nodes, in depth order.
    pub fn nodes(&self) -> &[HierarchyNode] {
        &self.nodes[..self.count]
    }

    /// Each node's parent index in depth order, [`Hierarchy::ROOT_SLOT`] for a root: the
    /// parents of [`Hierarchy::nodes`], one `u16` each. Every slot is below its own index
    /// or is the root slot, so `usize::from(slot) < index` tells a child from a root.
    pub fn parent_slots(&self) -> &[u16] {
        &self.parents[..self.count]
    }

    /// The node at `index`, if there is one.
    pub fn node(&self, index: NodeIndex) -> Option<&HierarchyNode> {
        self.nodes().get(index.get())
    }

    /// Parent of `index` (`None` for a root or an index out of range).
    pub fn parent_of(&self, index: NodeIndex) -> Option<NodeIndex> {
        self.node(index).and_then(|n| n.parent)
    }

    /// Index of the node called `name`.
    pub fn index_of(&self, name: &str) -> Option<NodeIndex> {
        self.nodes()
            .iter()
            .find(|n| n.name.as_str() == name)
            .map(|n| n.index)
    }

    /// True when `parent` is the parent of `child`.
    pub fn is_parent(&self, parent: NodeIndex, child: NodeIndex) -> bool {
        self.parent_of(child) == Some(parent)
    }

    /// True when `child` is a child of `parent`.
    pub fn is_child(&self, child: NodeIndex, parent: NodeIndex) -> bool {
        self.is_parent(parent, child)
    }

    /// True when `a` and `b` are distinct nodes with the same parent (two roots are
    /// siblings too: both hang from the object's space, as in the reference).
    pub fn is_sibling(&self, a: NodeIndex, b: NodeIndex) -> bool {
        a != b
            && a.get() < self.count
            && b.get() < self.count
            && self.parent_of(a) == self.parent_of(b)
    }

    /// True when `ancestor` lies on the path from `node` up to its root (not `node` itself).
    pub fn is_ancestor(&self, ancestor: NodeIndex, node: NodeIndex) -> bool {
        // Parents are strictly below their children, so this walk ends within `count` steps.
        let mut cur = self.parent_of(node);
        while let Some(p) = cur {
            if p == ancestor {
                return true;
            }
            cur = self.parent_of(p);
        }
        false
    }

    /// True when `descendant` lies below `node`.
    pub fn is_descendant(&self, descendant: NodeIndex, node: NodeIndex) -> bool {
        self.is_ancestor(node, descendant)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPECS: [NodeSpec<'static>; 5] = [
        NodeSpec::root("root"),
        NodeSpec::child("a", 0),
        NodeSpec::child("b", 0),
        NodeSpec::child("a1", 1),
        NodeSpec::child("a1x", 3),
    ];

    static H: Hierarchy<8> = match Hierarchy::from_specs(&SPECS) {
        Ok(h) => h,
        Err(_) => panic!("bad specs"),
    };

    #[test]
    fn parent_slots_are_the_nodes_parents_with_roots_above_every_index() {
        // Written from the specs, not from `nodes`: two roots, a deep child, a late root.
        let mut h: Hierarchy<8> = Hierarchy::from_specs(&SPECS).unwrap();
        h.push("second_root", None).unwrap();
        h.push("under_second", Some(5)).unwrap();
        let root = Hierarchy::<8>::ROOT_SLOT;
        assert_eq!(h.parent_slots(), &[root, 0, 0, 1, 3, root, 5]);
        for (i, slot) in h.parent_slots().iter().enumerate() {
            let is_child = usize::from(*slot) < i;
            assert_eq!(is_child, !h.nodes()[i].is_root(), "node {i}");
        }
        assert!(Hierarchy::<4>::new().parent_slots().is_empty());
    }

    #[test]
    fn queries() {
        let i = |n| H.index_of(n).unwrap();
        assert_eq!(H.count(), 5);
        assert_eq!(i("a1x"), NodeIndex(4));
        assert!(H.index_of("zz").is_none());
        assert!(H.is_parent(i("a"), i("a1")));
        assert!(!H.is_parent(i("root"), i("a1")));
        assert!(H.is_child(i("a1"), i("a")));
        assert!(H.is_sibling(i("a"), i("b")));
        assert!(!H.is_sibling(i("a"), i("a")));
        assert!(!H.is_sibling(i("a"), i("a1")));
        assert!(H.is_ancestor(i("root"), i("a1x")));
        assert!(H.is_ancestor(i("a"), i("a1x")));
        assert!(!H.is_ancestor(i("b"), i("a1x")));
        assert!(!H.is_ancestor(i("a1x"), i("a1x")));
        assert!(H.is_descendant(i("a1x"), i("root")));
        assert!(!H.is_descendant(i("root"), i("a1x")));
        assert!(H.node(NodeIndex(0)).unwrap().is_root());
        assert!(H.node(NodeIndex(9)).is_none());
    }

    #[test]
    fn capacity_error() {
        let r = Hierarchy::<4>::from_specs(&SPECS);
        assert_eq!(r, Err(HierarchyError::Capacity { capacity: 4 }));
    }

    #[test]
    fn name_too_long_error() {
        let long = "abcdefghijklmnopqrstuvwxyz012345"; // 32 bytes
        let ok = &long[..31];
        let mut h = Hierarchy::<4>::new();
        assert!(h.push(ok, None).is_ok());
        assert_eq!(
            h.push(long, Some(0)),
            Err(HierarchyError::NameTooLong { node: 1, len: 32 })
        );
    }

    #[test]
    fn empty_name_error() {
        let mut h = Hierarchy::<4>::new();
        assert_eq!(h.push("", None), Err(HierarchyError::EmptyName { node: 0 }));
    }

    #[test]
    fn duplicate_name_error() {
        let r = Hierarchy::<4>::from_specs(&[NodeSpec::root("x"), NodeSpec::child("x", 0)]);
        assert_eq!(r, Err(HierarchyError::DuplicateName { node: 1, first: 0 }));
    }

    #[test]
    fn parent_not_before_error() {
        let r = Hierarchy::<4>::from_specs(&[NodeSpec::root("x"), NodeSpec::child("y", 1)]);
        assert_eq!(
            r,
            Err(HierarchyError::ParentNotBefore { node: 1, parent: 1 })
        );
        let r = Hierarchy::<4>::from_specs(&[NodeSpec::root("x"), NodeSpec::child("y", 3)]);
        assert_eq!(
            r,
            Err(HierarchyError::ParentNotBefore { node: 1, parent: 3 })
        );
    }

    #[test]
    fn name_roundtrip() {
        let n = Name::new("shoulder_r").unwrap();
        assert_eq!(n.as_str(), "shoulder_r");
        assert!(n.eq_str("shoulder_r"));
        assert_eq!(n.to_heapless().as_str(), "shoulder_r");
        assert!(Name::new("é".repeat(16).as_str()).is_none());
    }
}
