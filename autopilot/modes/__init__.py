"""What each flight and dive mode does (behaviours, legs, AUTO); their identity and properties
live in one table, hauv.modes."""
