% GLAD behavior layer, the plan as time steps (joined with actions.lp): at each step one behavior,
% its effect being in the lane it reaches, until the goal; a problem (start lane, goal lane, horizon
% n, merge safety) over the map's facts.
%
% Problem:    start(L).  goal(L).  #const n = horizon.  first(L) / notfirst(L), optional.
%             window(L, Lo, Hi): the ego can be in lane L only at steps Lo..Hi (the fewest behaviors
%             from the start to L, and n minus the fewest from L to the goal); a lane without a
%             window is never entered. Windows only cut steps no plan within n can use.
%             safety(L1, L2, P): the estimated probability (percent) that merging from L1 into L2 is
%             safe now; a merge without a safety fact is taken as safe (P = 100).
% Output:     do(A, L2, I): at step I behavior A takes the ego into lane L2.
%             park(I): the ego parks at the goal at step I.

step(0..n-1).
inlane(L, 0) :- start(L).
arrived(I) :- inlane(L, I), goal(L).

% The steps at which each lane can be occupied.
open(L, Lo..Hi) :- window(L, Lo, Hi).

% One behavior a step until the goal is reached; then the ego stays and parks once.
1 { do(A, L2, I) : can(A, L1, L2), open(L2, I + 1) } 1 :- inlane(L1, I), step(I), not arrived(I).
inlane(L2, I + 1) :- do(_, L2, I).
inlane(L, I + 1) :- inlane(L, I), arrived(I), step(I).
park(I) :- arrived(I), not arrived(I - 1).
:- not arrived(n).

% Optional constraints on the first behavior (used when deciding about the merge at hand):
%   first(L): the plan starts by entering L;  notfirst(L): it does not.
:- first(L), not do(_, L, 0).
:- notfirst(L), do(_, L, 0).

% Never enter a lane twice: plans are simple paths.
:- inlane(L, I), inlane(L, J), I < J, not arrived(I).

% What each step costs (the objective is added by the caller, per method):
%   drive(I, M)  metres driven on the lane entered at step I (a merge stays on the same stretch);
%   turned(I)    step I is a turn (25 in the authors' cost);
%   risk(I, R)   R = 100 − round(100 μ), the risk in percent of a merge with an estimated μ (the
%                objective weighs it: 500 a percent in the authors' code).
drive(I, M) :- do(A, L2, I), not merge(A), length(L2, M).
turned(I) :- do(A, _, I), turn(A).
risk(I, 100 - P) :- do(A, L2, I), merge(A), inlane(L1, I), safety(L1, L2, P), P < 100.

#show do/3.
#show park/1.
