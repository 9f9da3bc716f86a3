% GLAD behavior layer, the plan as a path (joined with actions.lp and the whole town's facts): the
% same behaviors, preconditions, effects and costs as behaviors.lp, without time steps and without
% the horizon. A plan is a simple path of behaviors from the start lane to the goal lane; every plan
% of behaviors.lp within the horizon is one, so this is a relaxation: when its optimum takes at most
% n behaviors it is also the optimum of behaviors.lp at horizon n (the solver checks, and falls back
% to the steps when not).
%
% Grounded once per solver and objective (multi-shot): everything that changes from leg to leg is
% an external atom, false unless the solver sets it before a solve.
%
% Constants:  objective = 1 (metres + tc a turn + risk, then fewest behaviors) or
%             2 (pb a behavior + risk, then metres);  rpp = price of one percent of risk;
%             pb = price of one behavior (objective 2); tc = price of one turn (objective 1).
% Per leg:    start(L).  goal(L).
%             ok(L1, L2): a behavior from L1 to L2 can lie on a plan within the horizon (the
%             windows of behaviors.lp: Lo of L1 + 1 <= Hi of L2); no other behavior is taken.
%             first(L) / notfirst(L): as in behaviors.lp.
%             riskbit(L1, L2, B): bit B (0..6) of the risk in percent, 100 − round(100 μ), of the
%             merge from L1 into L2 (no bit set: a safe or unestimated merge).
% Output:     move(A, L1, L2): behavior A takes the ego from lane L1 into lane L2.

bit(0..6).
#external start(L) : lane(L).
#external goal(L) : lane(L).
#external ok(L1, L2) : can(_, L1, L2).
#external first(L) : lane(L).
#external notfirst(L) : lane(L).
#external riskbit(L1, L2, B) : can(A, L1, L2), merge(A), bit(B).

edge(A, L1, L2) :- can(A, L1, L2), ok(L1, L2).

% From the start, one behavior out of every lane reached, until the goal.
reached(L) :- start(L).
1 { move(A, L1, L2) : edge(A, L1, L2) } 1 :- reached(L1), not goal(L1).
reached(L2) :- move(_, _, L2).
:- goal(L), not reached(L).

% Never enter a lane twice (nor the start lane at all): plans are simple paths. A cycle away from
% the path cannot be chosen: its lanes are not reached.
:- lane(L), 2 { move(A, L1, L) : edge(A, L1, L) }.
:- move(_, _, L), start(L).

firstmove(L) :- start(S), move(_, S, L).
:- first(L), not firstmove(L).
:- notfirst(L), firstmove(L).

% Costs, keyed by the lane entered (each is entered once): metres of the lane entered, turns,
% merge risk bit by bit (as behaviors.lp's drive/turned/risk and the caller's objective).
drive(L2, M) :- move(A, _, L2), not merge(A), length(L2, M).
turned(L2) :- move(A, _, L2), turn(A).

#minimize { M@1, L, d : drive(L, M), objective = 1 ;
            tc@1, L, t : turned(L), objective = 1 ;
            1@0, L, b : move(_, _, L), objective = 1 ;
            pb@1, L, b : move(_, _, L), objective = 2 ;
            M@0, L, d : drive(L, M), objective = 2 ;
            (rpp * 2 ** B)@1, L2, r, B : move(A, L1, L2), merge(A), riskbit(L1, L2, B), rpp > 0 }.

#show move/3.
