// Fixture: a header that no module lists.
