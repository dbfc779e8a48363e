"""Motions for the league's Booster T1 and K1 (RCSSServerMJ): stabilised by the project's method, proven on the server.

* :mod:`optim.league.episode`: the replay protocol (beam, ramp, settle, motion, hold, fall check);
* :mod:`optim.league.problem`: the basis models of the leg traces and the batched, perturbed replays;
* :mod:`optim.league.verdict`: the success test and the baselines;
* :mod:`optim.league.run`: the search loop and its run folder (:mod:`optim.league.result`);
* :mod:`optim.league.verify`: the result played on the real server, beside our replay.
"""
