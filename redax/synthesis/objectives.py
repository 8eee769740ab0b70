"""Objectives given as automata: the product game and the controller with memory, in one call.

`solve(pre, automaton, labels)` builds the product (`redax.synthesis.product`), plays the game its
acceptance asks for on it, and wraps the product controller as an `AutomatonController`:

    reach:    the reach game to `F` on the product (`ReachGame`)
    buchi:    `νZ. μY. (F ∩ cpre(Z)) ∪ cpre(Y)` (`BuchiGame`)
    co-buchi: `μY. νZ. (F ∩ cpre(Z)) ∪ cpre(Y)` (`CoBuchiGame`)

with `F` the product states whose automaton state is accepting. The system's winning set is the
set of states that win from the start (`Product.project`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from redax.core.interface import Interface
from redax.synthesis.automaton import Automaton
from redax.synthesis.games import GameResult, IterationRecord, ReachGame
from redax.synthesis.memory import AutomatonController
from redax.synthesis.omega import BuchiGame, CoBuchiGame
from redax.synthesis.predecessors import Predecessor
from redax.synthesis.product import Label, Product


@dataclass
class ObjectiveResult:
    """The product, the game's result on it, and the controller with memory (None when the
    game gave no controller, e.g. an interrupted Büchi game)."""

    product: Product
    game: GameResult
    controller: AutomatonController | None

    @property
    def winning(self) -> Interface:
        """The system states that win from the start."""
        return self.product.project(self.game.winning.pred)


def product_game(product: Product) -> ReachGame | BuchiGame | CoBuchiGame:
    """The game of the automaton's acceptance on the product."""
    games: dict[str, Callable[[Predecessor, Interface], ReachGame | BuchiGame | CoBuchiGame]] = {
        "reach": ReachGame, "buchi": BuchiGame, "co-buchi": CoBuchiGame}
    return games[product.automaton.acceptance](product.pre, product.accepting())


def solve(pre: Predecessor, automaton: Automaton, labels: Mapping[str, Label], var: str = "q",
          *, steps: int | None = None, progress: bool = True,
          callback: Callable[[IterationRecord], None] | None = None,
          time_budget: float | None = None) -> ObjectiveResult:
    """Build the product of `pre` with `automaton` over `labels`, run its game (to the fixed
    point, `steps` (outer) iterations, or an interruption) and return the result."""
    product = Product(pre, automaton, labels, var)
    result = product_game(product).run(steps=steps, progress=progress, callback=callback,
                                       time_budget=time_budget)
    controller = None if result.controller is None else AutomatonController(
        result.controller, automaton, product.labels, var)
    return ObjectiveResult(product, result, controller)
