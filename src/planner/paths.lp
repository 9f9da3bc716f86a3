% GLAD behavior layer, the plan as a path (joined with actions.lp): the same behaviors, preconditions,
% effects and costs as behaviors.lp, without time steps and without the horizon. A plan is a simple
% path of behaviors from the start lane to the goal lane; every plan of behaviors.lp within the
% horizon is one, so this is a relaxation: when its optimum takes at most n behaviors it is also
% the optimum of behaviors.lp at horizon n (the solver checks, and falls back to the steps when not).
% Grounding needs no time index: one atom per behavior a lane allows, not one per step.
%
% Problem:    start(L).  goal(L).  #const n = horizon (only to keep the corridor).
%             window(L, Lo, Hi): as in behaviors.lp; a behavior from L1 to L2 is kept only where
%             a plan within n can take it (Lo of L1 + 1 <= Hi of L2).
%             first(L) / notfirst(L), safety(L1, L2, P): as in behaviors.lp.
% Output:     move(A, L1, L2): behavior A takes the ego from lane L1 into lane L2.

edge(A, L1, L2) :- can(A, L1, L2), window(L1, Lo, _), window(L2, _, Hi), Lo + 1 <= Hi.

% From the start, one behavior out of every lane reached, until the goal.
reached(L) :- start(L).
1 { move(A, L1, L2) : edge(A, L1, L2) } 1 :- reached(L1), not goal(L1).
reached(L2) :- move(_, _, L2).
:- goal(L), not reached(L).

% Never enter a lane twice (nor the start lane at all): plans are simple paths. A cycle away from
% the path cannot be chosen: its lanes are not reached.
:- lane(L), 2 { move(A, L1, L) : edge(A, L1, L) }.
:- start(L), move(_, _, L).

:- first(L), start(S), not move(_, S, L).
:- notfirst(L), start(S), move(_, S, L).

% Costs, keyed by the lane entered (each is entered once): metres of the lane entered, turns,
% merge risk in percent (as behaviors.lp's drive/turned/risk).
drive(L2, M) :- move(A, _, L2), not merge(A), length(L2, M).
turned(L2) :- move(A, _, L2), turn(A).
risk(L2, 100 - P) :- move(A, L1, L2), merge(A), safety(L1, L2, P), P < 100.

#show move/3.
