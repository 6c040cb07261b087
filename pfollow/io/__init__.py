"""What goes in and comes out: configuration files (:mod:`.config`, with the registry of kinds
in :mod:`.schema`) built into experiments (:mod:`.experiment`), recordings (:mod:`.recording`),
figures (:mod:`.plotting`), the Meshcat viewer (:mod:`.viewer`, :mod:`.meshcat_server`), the
pre-run report (:mod:`.inspection`) and the command line (:mod:`.cli`)."""
