//! Writers of equilibria: medit .mesh, VTK .vtu, PNG side view.
